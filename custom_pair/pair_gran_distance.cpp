/* ----------------------------------------------------------------------
   shearbox: pair style gran/distance (see pair_gran_distance.h and
   custom_pair/README.md for the law, its signs and its options).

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
   f_s' differs from f_s only through the mass of the neighbour (mass neighbor).
------------------------------------------------------------------------- */

#include "pair_gran_distance.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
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
#include <cstring>

using namespace LAMMPS_NS;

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
  mass_model = MASS_NEIGHBOR;
  xi = 2.0;
  cohesion = 0.0;
  cutoff_user = 0.0;
  cn_factor = cs_factor = 0.0;
  wall_bit = 0;
  cutoff_global = 0.0;
  count_contacts = count_sliding = 0.0;

  // compute pair gran/distance: [1] contacts, [2] contacts at the Coulomb limit
  nextra = 2;
  pvector = new double[nextra];
  pvector[0] = pvector[1] = 0.0;

  // single(): fn, fs on i, fs on j, 1 if i's side is at the Coulomb limit
  single_extra = 4;
  svector = new double[single_extra];
  for (int m = 0; m < single_extra; m++) svector[m] = 0.0;
}

/* ---------------------------------------------------------------------- */

PairGranDistance::~PairGranDistance()
{
  delete[] pvector;
  delete[] svector;
  pvector = nullptr;
  svector = nullptr;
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
  mass_model = MASS_NEIGHBOR;
  xi = 2.0;
  cohesion = 0.0;
  cutoff_user = 0.0;
  wall_group.clear();

  int iarg = 5;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair gran/distance: keyword '{}' needs a value", key);
    const std::string val = arg[iarg + 1];
    if (key == "tangential") {
      if (val == "distance")
        tangential_model = TANGENTIAL_DISTANCE;
      else if (val == "spring_literal")
        tangential_model = TANGENTIAL_SPRING_LITERAL;
      else
        error->all(FLERR,
                   "Pair gran/distance: tangential must be 'distance' or 'spring_literal', "
                   "got '{}'",
                   val);
    } else if (key == "mass") {
      if (val == "neighbor")
        mass_model = MASS_NEIGHBOR;
      else if (val == "reduced")
        mass_model = MASS_REDUCED;
      else
        error->all(FLERR, "Pair gran/distance: mass must be 'neighbor' or 'reduced', got '{}'",
                   val);
    } else if (key == "xi") {
      xi = utils::numeric(FLERR, val.c_str(), false, lmp);
      if (!(xi >= 0.0)) error->all(FLERR, "Pair gran/distance: xi must be >= 0, got {}", val);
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
    } else {
      error->all(FLERR,
                 "Pair gran/distance: unknown keyword '{}' (expected tangential, mass, xi, "
                 "cohesion, cutoff or walls)",
                 key);
    }
    iarg += 2;
  }

  cn_factor = 2.0 * hn * sqrt(kn);
  cs_factor = 2.0 * hs * sqrt(ks);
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

  // a radius-aware ("size") half list: pairs closer than radsum + skin
  int irequest = neighbor->request(this, instance_me);
  neighbor->requests[irequest]->size = 1;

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
   forces of one contact (i, j) in contact, both sides; see the header
   comment of this file for the frame
------------------------------------------------------------------------- */

inline void PairGranDistance::contact_forces(int i, int j, double nx, double ny, double delta,
                                             double dt, Contact &c) const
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

  // masses; a wall neighbour takes the other disc's mass (see README)
  double mi = atom->rmass[i];
  double mj = atom->rmass[j];
  if (wall_bit) {
    const int *mask = atom->mask;
    const bool wall_i = mask[i] & wall_bit;
    const bool wall_j = mask[j] & wall_bit;
    if (wall_j && !wall_i)
      mj = mi;
    else if (wall_i && !wall_j)
      mi = mj;
  }
  const double meff = mi * mj / (mi + mj);
  const double sqrt_meff = sqrt(meff);

  // normal: spring + dashpot, c_n = 2 h_n sqrt(m_eff k_n)
  c.fn = -kn * delta + cn_factor * sqrt_meff * vn;
  const double compressive = c.fn < 0.0 ? -c.fn : 0.0;
  const double cap = cohesion + mu * compressive;
  const double damp_s = cs_factor * sqrt_meff * vs;

  if (tangential_model == TANGENTIAL_DISTANCE) {
    // eq. (7)-(8): (xi/dt) (m vt + I/a^2 vth) + c_s vs, disc I/a^2 = m/2
    const double factor = xi / dt;
    if (mass_model == MASS_NEIGHBOR) {
      c.fs_i = factor * mj * (vt + DISC_INERTIA * vth) + damp_s;
      c.fs_j = factor * mi * (vt + DISC_INERTIA * vth) + damp_s;
    } else {
      c.fs_i = factor * meff * (vt + DISC_INERTIA * vth) + damp_s;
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

  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double dt = update->dt;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  double contacts = 0.0, sliding = 0.0;
  Contact c;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi_ = x[i][0];
    const double yi_ = x[i][1];
    const double ri = radius[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[j][0] - xi_;
      const double dy = x[j][1] - yi_;
      const double rsq = dx * dx + dy * dy;
      const double radsum = ri + radius[j];
      if (rsq >= radsum * radsum) continue;

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double nx = dx * rinv;
      const double ny = dy * rinv;
      contact_forces(i, j, nx, ny, radsum - r, dt, c);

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

  count_contacts = contacts;
  count_sliding = sliding;
  pvector[0] = contacts;
  pvector[1] = sliding;

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   one pair: fforce such that fforce * (x_i - x_j) is the normal force on i;
   svector = fn (paper's sign, on i), fs on i, fs on j, 1 if i's side slides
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
  Contact c;
  contact_forces(i, j, dx / r, dy / r, radsum - r, update->dt, c);
  fforce = -c.fn / r;
  svector[0] = c.fn;
  svector[1] = c.fs_i;
  svector[2] = c.fs_j;
  svector[3] = c.slide_i;
  return 0.0;
}

/* ---------------------------------------------------------------------- */

void *PairGranDistance::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "contacts") == 0) return (void *) &count_contacts;
  if (strcmp(name, "sliding") == 0) return (void *) &count_sliding;
  return nullptr;
}
