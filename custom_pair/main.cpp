/* ----------------------------------------------------------------------
   lmp_shearbox: the LAMMPS executable of Debian's liblammps with shearbox's
   pair style gran/distance added. It takes exactly lmp's command line
   (-in, -var, -log, -screen, -echo, ... and MPI via mpirun).

   Debian's LAMMPS has no PLUGIN package, so the style is registered by
   inserting its creator into the public map Force::pair_map before the
   input is read.
------------------------------------------------------------------------- */

#include "force.h"
#include "input.h"
#include "lammps.h"
#include "pair_gran_distance.h"

#include <mpi.h>

using namespace LAMMPS_NS;

namespace {

Pair *create_gran_distance(LAMMPS *lmp)
{
  return new PairGranDistance(lmp);
}

}    // namespace

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);

  auto *lammps = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  (*lammps->force->pair_map)["gran/distance"] = &create_gran_distance;
  lammps->input->file();
  delete lammps;

  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  return 0;
}
