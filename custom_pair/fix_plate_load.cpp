/* ----------------------------------------------------------------------
   shearbox: fix plate/load (see fix_plate_load.h).
------------------------------------------------------------------------- */

#include "fix_plate_load.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "variable.h"

#include <mpi.h>

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

FixPlateLoad::FixPlateLoad(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), load_per_atom(0.0), variable_index(-1), dtv(0.0), dtf(0.0),
    indexed_nlocal(-1)
{
  if (narg != 4) error->all(FLERR, "Illegal fix plate/load command: expected 'fix ID group plate/load value'");
  if (std::strncmp(arg[3], "v_", 2) == 0) {
    variable_name = arg[3] + 2;
  } else {
    load_per_atom = utils::numeric(FLERR, arg[3], false, lmp);
  }
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extvector = 1;
  time_integrate = 1;
  original_total[0] = original_total[1] = original_total[2] = 0.0;
}

int FixPlateLoad::setmask()
{
  return INITIAL_INTEGRATE | FINAL_INTEGRATE | POST_FORCE | PRE_NEIGHBOR;
}

void FixPlateLoad::init()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
  if (!atom->rmass_flag) error->all(FLERR, "Fix plate/load needs per-atom masses (atom_style sphere)");
  if (!variable_name.empty()) {
    variable_index = input->variable->find(variable_name.c_str());
    if (variable_index < 0)
      error->all(FLERR, "Fix plate/load: variable {} does not exist", variable_name);
    if (!input->variable->equalstyle(variable_index))
      error->all(FLERR, "Fix plate/load: variable {} is not equal-style", variable_name);
  }
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix plate/load supports run_style verlet only");
}

void FixPlateLoad::index_plate_atoms()
{
  // ascending local index: the sums below run in the order fix aveforce's loop has
  plate_atoms.clear();
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) plate_atoms.push_back(i);
  indexed_nlocal = nlocal;
}

void FixPlateLoad::setup_pre_neighbor()
{
  index_plate_atoms();
}

void FixPlateLoad::pre_neighbor()
{
  // atoms may have been exchanged or sorted since the last build: index again
  index_plate_atoms();
}

void FixPlateLoad::setup(int vflag)
{
  if (indexed_nlocal != atom->nlocal) index_plate_atoms();
  post_force(vflag);
}

// half a step of velocity from the force, on the plate's atoms (velocity Verlet's kick,
// the same arithmetic as fix nve); each atom's update is independent of the others', so
// kicking all before drifting all gives the same numbers as doing both atom by atom
void FixPlateLoad::kick()
{
  double **v = atom->v;
  double **f = atom->f;
  const double *rmass = atom->rmass;
  for (const int i : plate_atoms) {
    const double dtfm = dtf / rmass[i];
    v[i][0] += dtfm * f[i][0];
    v[i][1] += dtfm * f[i][1];
    v[i][2] += dtfm * f[i][2];
  }
}

void FixPlateLoad::initial_integrate(int /*vflag*/)
{
  kick();
  double **x = atom->x;
  double **v = atom->v;
  for (const int i : plate_atoms) {
    x[i][0] += dtv * v[i][0];
    x[i][1] += dtv * v[i][1];
    x[i][2] += dtv * v[i][2];
  }
}

void FixPlateLoad::post_force(int /*vflag*/)
{
  double **f = atom->f;
  // the plate's force as the specimen left it; then held in x and z
  double local[4] = {0.0, 0.0, 0.0, 0.0};
  for (const int i : plate_atoms) {
    local[0] += f[i][0];
    local[1] += f[i][1];
    local[2] += f[i][2];
    local[3] += 1.0;
    f[i][0] = 0.0;
    f[i][2] = 0.0;
  }
  double total[4];
  MPI_Allreduce(local, total, 4, MPI_DOUBLE, MPI_SUM, world);
  original_total[0] = total[0];
  original_total[1] = total[1];
  original_total[2] = total[2];
  const int count = static_cast<int>(total[3]);
  if (count == 0) return;
  if (variable_index >= 0) {
    modify->clearstep_compute();
    load_per_atom = input->variable->compute_equal(variable_index);
    modify->addstep_compute(update->ntimestep + 1);
  }
  // every plate atom gets the mean vertical force plus the load
  const double vertical = total[1] / count + load_per_atom;
  for (const int i : plate_atoms) f[i][1] = vertical;
}

void FixPlateLoad::final_integrate()
{
  kick();
}

double FixPlateLoad::compute_vector(int n)
{
  return original_total[n];
}
