/* ----------------------------------------------------------------------
   shearbox: pair style gran/distance (see pair_gran_distance.h and
   custom_pair/README.md for the laws, their signs and their options).

   Frame of one contact, seen from disc i (the paper's Fig. 1):
     n  unit vector from the centre of i to the centre of j
     s  n turned 90 degrees counter-clockwise: s = (-n_y, n_x)
     delta   overlap a_i + a_j - |x_j - x_i|  (> 0 in contact)
     vn      (v_j - v_i).n                     (< 0 while approaching)
     vt      (v_j - v_i).s                     the paper's  dot(delta_t)
     vth     -(a_i w_i + a_j w_j)              the paper's  dot(delta_theta):
             slip of j's contact point relative to i's due to spin
     vs      vt + vth                          the paper's  dot(delta_s)
   Forces on i: f_n n + f_s s, torque f_s a_i (counter-clockwise > 0).
   Seen from j (n' = -n, s' = -s) vt, vth, vs and f_n are the same numbers,
   so the force on j is -f_n n - f_s' s and its torque f_s' a_j, where
   f_s' differs from f_s only through the mass of the neighbour (tangential
   distance, mass neighbor).

   The tangential spring (tangential spring) of a contact is kept by a fix
   NEIGH_HISTORY as one number per contact: its force on i along s. Because
   s turns with n, the stored force vector f_e s turns rigidly with the
   contact; seen from j the number is the same (f_e on j along s'), so the
   history is handed from i to j unchanged (transfer_history()).
------------------------------------------------------------------------- */

#include "pair_gran_distance.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "fix_neigh_history.h"
#include "fix_nve_sphere.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;

const char *const PairGranDistance::HISTORY_FIX_ID = "NEIGH_HISTORY_GRAN_DISTANCE";

namespace {

// Reads the moment-of-inertia prefactor of a fix nve/sphere (0.4 sphere, 0.5 disc):
// a pointer to the protected member, formed inside a derived class, as C++ allows.
struct NVESpherePeek : public FixNVESphere {
  static double inertia_of(FixNVESphere *fix)
  {
    double FixNVESphere::*member = &NVESpherePeek::inertia;
    return fix->*member;
  }
};

// I / a^2 of a disc of mass m: 1/2 m (I = 1/2 m a^2)
constexpr double DISC_INERTIA = 0.5;

const std::string DUMMY_SUFFIX = "_DUMMY";

}    // namespace

/* ---------------------------------------------------------------------- */

PairGranDistance::PairGranDistance(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  no_virial_fdotr_compute = 0;
  finitecutflag = 1;
  restartinfo = 0;
  one_coeff = 1;

  kn = ks = hn = hs = mu = 0.0;
  tangential_model = TANGENTIAL_DISTANCE;
  normal_model = NORMAL_LINEAR;
  mass_model = MASS_NEIGHBOR;
  xi = 2.0;
  cohesion = 0.0;
  cutoff_user = 0.0;
  cn_factor = cs_factor = ks_tangent = 0.0;
  wall_bit = 0;
  smooth_bit = 0;
  history = 0;
  cutoff_global = 0.0;
  neighprev = 0;

  // the tangential spring seen from j is the same number as seen from i
  nondefault_history_transfer = 1;
  beyond_contact = 0;

  // compute pair gran/distance: [1] contacts, [2] contacts at the Coulomb limit
  nextra = 2;
  pvector = new double[nextra];
  pvector[0] = pvector[1] = 0.0;

  // single(): fn, fs on i, fs on j, 1 if i's side is at the Coulomb limit
  single_extra = 4;
  svector = new double[single_extra];
  for (int m = 0; m < single_extra; m++) svector[m] = 0.0;

  // a placeholder fix, replaced by the fix NEIGH_HISTORY in init_style() if the law has
  // a tangential spring, so that the history fix keeps this place in the fix list
  const std::string id = HISTORY_FIX_ID;
  if (modify->find_fix(id) >= 0 || modify->find_fix(id + DUMMY_SUFFIX) >= 0)
    error->all(FLERR,
               "Pair gran/distance: only one instance of the style is supported "
               "(fix {} exists already)",
               id);
  fix_history = modify->add_fix(id + DUMMY_SUFFIX + " all DUMMY");
  fix_history_is_dummy = 1;
}

/* ---------------------------------------------------------------------- */

PairGranDistance::~PairGranDistance()
{
  delete[] pvector;
  delete[] svector;
  pvector = nullptr;
  svector = nullptr;
  const std::string id =
      fix_history_is_dummy ? std::string(HISTORY_FIX_ID) + DUMMY_SUFFIX : HISTORY_FIX_ID;
  if (modify->find_fix(id) >= 0) modify->delete_fix(id);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

/* ---------------------------------------------------------------------- */

void PairGranDistance::allocate()
{
  allocated = 1;
  int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
}

/* ----------------------------------------------------------------------
   pair_style gran/distance kn ks hn hs mu [keyword value ...]
------------------------------------------------------------------------- */

void PairGranDistance::settings(int narg, char **arg)
{
  if (narg < 5)
    error->all(FLERR,
               "Illegal pair_style gran/distance command: expected "
               "kn ks hn hs mu [keyword value ...], got {} argument(s)",
               narg);

  kn = utils::numeric(FLERR, arg[0], false, lmp);
  ks = utils::numeric(FLERR, arg[1], false, lmp);
  hn = utils::numeric(FLERR, arg[2], false, lmp);
  hs = utils::numeric(FLERR, arg[3], false, lmp);
  mu = utils::numeric(FLERR, arg[4], false, lmp);

  if (!(kn > 0.0)) error->all(FLERR, "Pair gran/distance: kn must be > 0, got {}", arg[0]);
  if (!(ks >= 0.0)) error->all(FLERR, "Pair gran/distance: ks must be >= 0, got {}", arg[1]);
  if (!(hn >= 0.0)) error->all(FLERR, "Pair gran/distance: hn must be >= 0, got {}", arg[2]);
  if (!(hs >= 0.0)) error->all(FLERR, "Pair gran/distance: hs must be >= 0, got {}", arg[3]);
  if (!(mu >= 0.0)) error->all(FLERR, "Pair gran/distance: mu must be >= 0, got {}", arg[4]);

  tangential_model = TANGENTIAL_DISTANCE;
  normal_model = NORMAL_LINEAR;
  mass_model = MASS_NEIGHBOR;
  xi = 2.0;
  cohesion = 0.0;
  cutoff_user = 0.0;
  wall_group.clear();
  smooth_group.clear();
  int mass_given = 0, xi_given = 0;

  int iarg = 5;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair gran/distance: keyword '{}' needs a value", key);
    const std::string val = arg[iarg + 1];
    if (key == "tangential") {
      if (val == "distance")
        tangential_model = TANGENTIAL_DISTANCE;
      else if (val == "spring")
        tangential_model = TANGENTIAL_SPRING;
      else if (val == "spring_literal")
        tangential_model = TANGENTIAL_SPRING_LITERAL;
      else
        error->all(FLERR,
                   "Pair gran/distance: tangential must be 'distance', 'spring' or "
                   "'spring_literal', got '{}'",
                   val);
    } else if (key == "normal") {
      if (val == "linear")
        normal_model = NORMAL_LINEAR;
      else if (val == "power15")
        normal_model = NORMAL_POWER15;
      else
        error->all(FLERR, "Pair gran/distance: normal must be 'linear' or 'power15', got '{}'",
                   val);
    } else if (key == "mass") {
      if (val == "neighbor")
        mass_model = MASS_NEIGHBOR;
      else if (val == "reduced")
        mass_model = MASS_REDUCED;
      else
        error->all(FLERR, "Pair gran/distance: mass must be 'neighbor' or 'reduced', got '{}'",
                   val);
      mass_given = 1;
    } else if (key == "xi") {
      xi = utils::numeric(FLERR, val.c_str(), false, lmp);
      if (!(xi >= 0.0)) error->all(FLERR, "Pair gran/distance: xi must be >= 0, got {}", val);
      xi_given = 1;
    } else if (key == "cohesion") {
      cohesion = utils::numeric(FLERR, val.c_str(), false, lmp);
      if (!(cohesion >= 0.0))
        error->all(FLERR, "Pair gran/distance: cohesion must be >= 0, got {}", val);
    } else if (key == "cutoff") {
      cutoff_user = utils::numeric(FLERR, val.c_str(), false, lmp);
      if (!(cutoff_user > 0.0))
        error->all(FLERR, "Pair gran/distance: cutoff must be > 0, got {}", val);
    } else if (key == "walls") {
      wall_group = val;
    } else if (key == "smooth") {
      smooth_group = val;
    } else {
      error->all(FLERR,
                 "Pair gran/distance: unknown keyword '{}' (expected tangential, normal, mass, "
                 "xi, cohesion, cutoff, walls or smooth)",
                 key);
    }
    iarg += 2;
  }

  // keywords that would be silently ignored are refused
  if (tangential_model != TANGENTIAL_DISTANCE) {
    const char *name = tangential_model == TANGENTIAL_SPRING ? "spring" : "spring_literal";
    if (mass_given)
      error->all(FLERR,
                 "Pair gran/distance: keyword 'mass' has no effect under tangential {} "
                 "(it chooses the mass of the distance conversion, eq. 7): remove it",
                 name);
    if (xi_given)
      error->all(FLERR,
                 "Pair gran/distance: keyword 'xi' has no effect under tangential {} "
                 "(it is the coefficient of the distance conversion, eq. 7): remove it",
                 name);
    if (!wall_group.empty())
      error->all(FLERR,
                 "Pair gran/distance: keyword 'walls' has no effect under tangential {} "
                 "(it sets the neighbour mass of the distance conversion, eq. 7; dashpots "
                 "always use the pair's reduced mass): remove it",
                 name);
  } else if (mass_model == MASS_REDUCED && !wall_group.empty()) {
    error->all(FLERR,
               "Pair gran/distance: keyword 'walls' has no effect with mass reduced (the "
               "reduced mass of the pair is used for walls too): remove it");
  }

  history = (tangential_model == TANGENTIAL_SPRING) ? 1 : 0;
  if (normal_model == NORMAL_LINEAR) {
    cn_factor = 2.0 * hn * sqrt(kn);
    cs_factor = 2.0 * hs * sqrt(ks);
    ks_tangent = ks;
  } else {
    // tangent stiffnesses 1.5 k delta^1/2: dashpot 2 h sqrt(m_eff 1.5 k) delta^1/4
    cn_factor = 2.0 * hn * sqrt(1.5 * kn);
    cs_factor = 2.0 * hs * sqrt(1.5 * ks);
    ks_tangent = 1.5 * ks;
  }
}

/* ----------------------------------------------------------------------
   pair_coeff * *   (all parameters are global)
------------------------------------------------------------------------- */

void PairGranDistance::coeff(int narg, char **arg)
{
  if (narg != 2)
    error->all(FLERR,
               "Pair gran/distance: pair_coeff takes only the two type ranges "
               "(pair_coeff * *); the parameters are set by pair_style");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Pair gran/distance: pair_coeff matched no type pair");
}

/* ---------------------------------------------------------------------- */

void PairGranDistance::init_style()
{
  if (domain->dimension != 2)
    error->all(FLERR,
               "Pair gran/distance supports 2D discs only (dimension 2), this is dimension {}",
               domain->dimension);
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "Pair gran/distance requires atom attributes radius, rmass, omega and torque "
               "(atom_style sphere)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR,
               "Pair gran/distance requires ghost atoms to store velocity: "
               "add 'comm_modify vel yes'");
  if (update->dt <= 0.0) error->all(FLERR, "Pair gran/distance: time step must be > 0");
  if (history && atom->tag_enable == 0)
    error->all(FLERR, "Pair gran/distance: tangential spring requires atom IDs");

  // the law assumes disc inertia (I = 1/2 m a^2): refuse a sphere integrator
  for (int m = 0; m < modify->nfix; m++) {
    Fix *fix = modify->fix[m];
    auto *nve_sphere = dynamic_cast<FixNVESphere *>(fix);
    if (nve_sphere) {
      double prefactor = NVESpherePeek::inertia_of(nve_sphere);
      if (prefactor != DISC_INERTIA)
        error->all(FLERR,
                   "Pair gran/distance assumes disc inertia 1/2 m a^2, but fix {} "
                   "(nve/sphere) integrates spheres (inertia factor {}): add 'disc' to it",
                   fix->id, prefactor);
    }
  }

  wall_bit = 0;
  if (!wall_group.empty()) {
    int igroup = group->find(wall_group);
    if (igroup < 0)
      error->all(FLERR, "Pair gran/distance: walls group '{}' does not exist", wall_group);
    wall_bit = group->bitmask[igroup];
  }
  smooth_bit = 0;
  if (!smooth_group.empty()) {
    int igroup = group->find(smooth_group);
    if (igroup < 0)
      error->all(FLERR, "Pair gran/distance: smooth group '{}' does not exist", smooth_group);
    smooth_bit = group->bitmask[igroup];
  }

  // a radius-aware ("size") half list: pairs closer than radsum + skin; with a spring,
  // the list also flags the pairs whose history fix NEIGH_HISTORY must carry over
  int irequest = neighbor->request(this, instance_me);
  neighbor->requests[irequest]->size = 1;
  if (history) neighbor->requests[irequest]->history = 1;

  // first init with a spring: the fix NEIGH_HISTORY replaces the placeholder. Its ID is
  // fixed, so a fix of that ID in a restart file gets its springs back here.
  if (history && fix_history_is_dummy) {
    const std::string id = HISTORY_FIX_ID;
    fix_history = modify->replace_fix(id + DUMMY_SUFFIX, id + " all NEIGH_HISTORY 1", 1);
    fix_history_is_dummy = 0;
  }
  if (history) {
    int ifix = modify->find_fix(HISTORY_FIX_ID);
    if (ifix < 0)
      error->all(FLERR, "Pair gran/distance: its fix {} was deleted", HISTORY_FIX_ID);
    fix_history = modify->fix[ifix];
    static_cast<FixNeighHistory *>(fix_history)->pair = this;
  }

  // largest contact distance: twice the largest radius now in the system
  double maxrad_local = 0.0;
  double *radius = atom->radius;
  for (int i = 0; i < atom->nlocal; i++) maxrad_local = MAX(maxrad_local, radius[i]);
  double maxrad = 0.0;
  MPI_Allreduce(&maxrad_local, &maxrad, 1, MPI_DOUBLE, MPI_MAX, world);
  if (cutoff_user > 0.0) {
    if (cutoff_user < 2.0 * maxrad * (1.0 - 1e-12))
      error->all(FLERR,
                 "Pair gran/distance: cutoff {} is smaller than the largest radius sum in "
                 "the system, {}: contacts would be missed",
                 cutoff_user, 2.0 * maxrad);
    cutoff_global = cutoff_user;
  } else {
    cutoff_global = 2.0 * maxrad;
    if (cutoff_global <= 0.0)
      error->all(FLERR,
                 "Pair gran/distance: no particles with radius > 0; give 'cutoff D' for "
                 "particles inserted later");
  }
}

/* ---------------------------------------------------------------------- */

double PairGranDistance::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair gran/distance: pair_coeff not set for types {} {}", i, j);
  return cutoff_global;
}

/* ----------------------------------------------------------------------
   the tangential spring of a contact is the same number seen from j
------------------------------------------------------------------------- */

void PairGranDistance::transfer_history(double *source, double *target)
{
  target[0] = source[0];
}

/* ----------------------------------------------------------------------
   forces of one contact (i, j) in contact, both sides; see the header
   comment of this file for the frame.
   spring: the contact's tangential spring (tangential spring only);
   update = 0 leaves it as it is (setup, single())
------------------------------------------------------------------------- */

template <int TANGENTIAL, int NORMAL>
inline void PairGranDistance::contact_forces(int i, int j, double nx, double ny, double delta,
                                             double dt, double *spring, int update,
                                             Contact &c) const
{
  const double *const vi = atom->v[i];
  const double *const vj = atom->v[j];
  const double ri = atom->radius[i];
  const double rj = atom->radius[j];
  const double wi = atom->omega[i][2];
  const double wj = atom->omega[j][2];
  const double sx = -ny;
  const double sy = nx;

  const double vrx = vj[0] - vi[0];
  const double vry = vj[1] - vi[1];
  const double vn = vrx * nx + vry * ny;
  const double vt = vrx * sx + vry * sy;
  const double vth = -(ri * wi + rj * wj);
  const double vs = vt + vth;

  // dashpots: the real reduced mass of the two discs, walls and plate included
  const double mi = atom->rmass[i];
  const double mj = atom->rmass[j];
  const double meff = mi * mj / (mi + mj);
  const double sqrt_meff = sqrt(meff);

  // normal spring and the dashpots' stiffness: linear k delta, or k delta^3/2 with
  // the tangent stiffness 1.5 k delta^1/2 in the dashpots (power15)
  double f_elastic, damp_scale, sqrt_delta = 0.0;
  if (NORMAL == NORMAL_LINEAR) {
    f_elastic = kn * delta;
    damp_scale = sqrt_meff;
  } else {
    sqrt_delta = sqrt(delta);
    f_elastic = kn * delta * sqrt_delta;
    damp_scale = sqrt_meff * sqrt(sqrt_delta);
  }

  // normal: spring + dashpot, c_n = 2 h_n sqrt(m_eff k_n)
  c.fn = -f_elastic + cn_factor * damp_scale * vn;

  // a frictionless (smooth) atom: no tangential force, no spring, never at the cap
  if (smooth_bit && ((atom->mask[i] | atom->mask[j]) & smooth_bit)) {
    if (TANGENTIAL == TANGENTIAL_SPRING && update) *spring = 0.0;
    c.fs_i = c.fs_j = 0.0;
    c.slide_i = c.slide_j = 0;
    return;
  }

  const double compressive = c.fn < 0.0 ? -c.fn : 0.0;
  const double cap = cohesion + mu * compressive;
  const double damp_s = cs_factor * damp_scale * vs;

  if (TANGENTIAL == TANGENTIAL_SPRING) {
    // incremental spring f_e += k_t vs dt (k_t = k_s, or 1.5 k_s delta^1/2), plus the
    // dashpot; at the cap the total takes the trial force's sign and the spring keeps
    // what the cap leaves after the dashpot
    double f_e = *spring;
    if (update) f_e += (NORMAL == NORMAL_LINEAR ? ks_tangent : ks_tangent * sqrt_delta) * vs * dt;
    double f = f_e + damp_s;
    int slide = 0;
    if (fabs(f) > cap) {
      f = f > 0.0 ? cap : -cap;
      f_e = f - damp_s;
      slide = 1;
    }
    if (update) *spring = f_e;
    c.fs_i = c.fs_j = f;
    c.slide_i = c.slide_j = slide;
    return;
  }

  if (TANGENTIAL == TANGENTIAL_DISTANCE) {
    // eq. (7)-(8): (xi/dt) (M vt + I/a^2 vth) + c_s vs, disc I/a^2 = M/2
    const double factor = xi / dt;
    const double motion = vt + DISC_INERTIA * vth;
    if (mass_model == MASS_NEIGHBOR) {
      // the neighbour's mass; a wall or plate neighbour takes the grain's own (README)
      double m_for_i = mj, m_for_j = mi;
      if (wall_bit) {
        const int *mask = atom->mask;
        const bool wall_i = mask[i] & wall_bit;
        const bool wall_j = mask[j] & wall_bit;
        if (wall_j && !wall_i)
          m_for_i = mi;
        else if (wall_i && !wall_j)
          m_for_j = mj;
      }
      c.fs_i = factor * m_for_i * motion + damp_s;
      c.fs_j = factor * m_for_j * motion + damp_s;
    } else {
      c.fs_i = factor * meff * motion + damp_s;
      c.fs_j = c.fs_i;
    }
  } else {
    // eq. (1) read literally: k_s (vs dt) sqrt(|vs dt|) + c_s vs
    const double step = vs * dt;
    c.fs_i = ks * step * sqrt(fabs(step)) + damp_s;
    c.fs_j = c.fs_i;
  }

  // eq. (9): Coulomb cap sgn(vs) (C + mu (-f_n))
  const double capped = vs > 0.0 ? cap : (vs < 0.0 ? -cap : 0.0);
  c.slide_i = c.slide_j = 0;
  if (fabs(c.fs_i) > cap) {
    c.fs_i = capped;
    c.slide_i = 1;
  }
  if (fabs(c.fs_j) > cap) {
    c.fs_j = capped;
    c.slide_j = 1;
  }
}

/* ---------------------------------------------------------------------- */

void PairGranDistance::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  if (normal_model == NORMAL_LINEAR) {
    if (tangential_model == TANGENTIAL_SPRING)
      eval<TANGENTIAL_SPRING, NORMAL_LINEAR>();
    else if (tangential_model == TANGENTIAL_DISTANCE)
      eval<TANGENTIAL_DISTANCE, NORMAL_LINEAR>();
    else
      eval<TANGENTIAL_SPRING_LITERAL, NORMAL_LINEAR>();
  } else {
    if (tangential_model == TANGENTIAL_SPRING)
      eval<TANGENTIAL_SPRING, NORMAL_POWER15>();
    else if (tangential_model == TANGENTIAL_DISTANCE)
      eval<TANGENTIAL_DISTANCE, NORMAL_POWER15>();
    else
      eval<TANGENTIAL_SPRING_LITERAL, NORMAL_POWER15>();
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ---------------------------------------------------------------------- */

template <int TANGENTIAL, int NORMAL> void PairGranDistance::eval()
{
  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double dt = update->dt;
  // the springs advance once per step: not while setup() recomputes the forces
  const int update_springs = update->setupflag ? 0 : 1;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = nullptr;
  double **firstspring = nullptr;
  if (TANGENTIAL == TANGENTIAL_SPRING) {
    auto *fix = static_cast<FixNeighHistory *>(fix_history);
    firsttouch = fix->firstflag;
    firstspring = fix->firstvalue;
  }

  double contacts = 0.0, sliding = 0.0;
  Contact c;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi_ = x[i][0];
    const double yi_ = x[i][1];
    const double ri = radius[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    int *touch = nullptr;
    double *springs = nullptr;
    if (TANGENTIAL == TANGENTIAL_SPRING) {
      touch = firsttouch[i];
      springs = firstspring[i];
    }

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[j][0] - xi_;
      const double dy = x[j][1] - yi_;
      const double rsq = dx * dx + dy * dy;
      const double radsum = ri + radius[j];
      if (rsq >= radsum * radsum) {
        if (TANGENTIAL == TANGENTIAL_SPRING) {
          // apart: the contact and its spring are gone
          touch[jj] = 0;
          springs[jj] = 0.0;
        }
        continue;
      }

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double nx = dx * rinv;
      const double ny = dy * rinv;
      double *spring = nullptr;
      if (TANGENTIAL == TANGENTIAL_SPRING) {
        touch[jj] = 1;
        spring = &springs[jj];
      }
      contact_forces<TANGENTIAL, NORMAL>(i, j, nx, ny, radsum - r, dt, spring, update_springs,
                                         c);

      // force on i: fn n + fs_i s, s = (-ny, nx)
      const double fx = c.fn * nx - c.fs_i * ny;
      const double fy = c.fn * ny + c.fs_i * nx;
      f[i][0] += fx;
      f[i][1] += fy;
      torque[i][2] += c.fs_i * ri;

      // each contact counted once over all ranks (newton off: both ranks see it)
      const double weight = (newton_pair || j < nlocal) ? 1.0 : 0.5;
      contacts += weight;
      sliding += weight * 0.5 * (c.slide_i + c.slide_j);

      if (newton_pair || j < nlocal) {
        // force on j: -fn n - fs_j s
        f[j][0] -= c.fn * nx - c.fs_j * ny;
        f[j][1] -= c.fn * ny + c.fs_j * nx;
        torque[j][2] += c.fs_j * radius[j];
      }

      if (evflag) {
        // virial from the force on i; x_i - x_j = -(dx, dy)
        ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, 0.0, -dx, -dy, 0.0);
      }
    }
  }

  pvector[0] = contacts;
  pvector[1] = sliding;
}

/* ----------------------------------------------------------------------
   the stored spring of pair (i, j) in the pair's neighbour list, or nullptr
------------------------------------------------------------------------- */

double *PairGranDistance::spring_of(int i, int j)
{
  if (!history || fix_history_is_dummy || list == nullptr) return nullptr;
  auto *fix = static_cast<FixNeighHistory *>(fix_history);
  if (fix->firstvalue == nullptr) return nullptr;
  // search the whole list of i, starting after the last hit (the next pair asked for
  // is usually the next neighbour); also try i in j's list
  for (int pass = 0; pass < 2; pass++) {
    const int a = pass == 0 ? i : j;
    const int b = pass == 0 ? j : i;
    if (a >= atom->nlocal) continue;
    const int jnum = list->numneigh[a];
    const int *jlist = list->firstneigh[a];
    for (int k = 0; k < jnum; k++) {
      neighprev++;
      if (neighprev >= jnum) neighprev = 0;
      if ((jlist[neighprev] & NEIGHMASK) == b) return &fix->firstvalue[a][neighprev];
    }
  }
  return nullptr;
}

/* ---------------------------------------------------------------------- */

template <int TANGENTIAL, int NORMAL>
void PairGranDistance::single_contact(int i, int j, double nx, double ny, double delta,
                                      double *spring, Contact &c) const
{
  contact_forces<TANGENTIAL, NORMAL>(i, j, nx, ny, delta, update->dt, spring, 0, c);
}

/* ----------------------------------------------------------------------
   one pair: fforce such that fforce * (x_i - x_j) is the normal force on i;
   svector = fn (paper's sign, on i), fs on i, fs on j, 1 if i's side slides.
   A spring is read as the last step left it (it does not advance here).
------------------------------------------------------------------------- */

double PairGranDistance::single(int i, int j, int /*itype*/, int /*jtype*/, double rsq,
                                double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  const double radsum = atom->radius[i] + atom->radius[j];
  if (rsq >= radsum * radsum) {
    fforce = 0.0;
    for (int m = 0; m < single_extra; m++) svector[m] = 0.0;
    return 0.0;
  }
  double **x = atom->x;
  const double dx = x[j][0] - x[i][0];
  const double dy = x[j][1] - x[i][1];
  const double r = sqrt(rsq);
  const double nx = dx / r, ny = dy / r, delta = radsum - r;
  double spring_zero = 0.0;
  double *spring = nullptr;
  if (history) {
    spring = spring_of(i, j);
    if (spring == nullptr) spring = &spring_zero;
  }
  Contact c;
  if (normal_model == NORMAL_LINEAR) {
    if (tangential_model == TANGENTIAL_SPRING)
      single_contact<TANGENTIAL_SPRING, NORMAL_LINEAR>(i, j, nx, ny, delta, spring, c);
    else if (tangential_model == TANGENTIAL_DISTANCE)
      single_contact<TANGENTIAL_DISTANCE, NORMAL_LINEAR>(i, j, nx, ny, delta, spring, c);
    else
      single_contact<TANGENTIAL_SPRING_LITERAL, NORMAL_LINEAR>(i, j, nx, ny, delta, spring, c);
  } else {
    if (tangential_model == TANGENTIAL_SPRING)
      single_contact<TANGENTIAL_SPRING, NORMAL_POWER15>(i, j, nx, ny, delta, spring, c);
    else if (tangential_model == TANGENTIAL_DISTANCE)
      single_contact<TANGENTIAL_DISTANCE, NORMAL_POWER15>(i, j, nx, ny, delta, spring, c);
    else
      single_contact<TANGENTIAL_SPRING_LITERAL, NORMAL_POWER15>(i, j, nx, ny, delta, spring,
                                                                c);
  }
  fforce = -c.fn / r;
  svector[0] = c.fn;
  svector[1] = c.fs_i;
  svector[2] = c.fs_j;
  svector[3] = c.slide_i;
  return 0.0;
}

