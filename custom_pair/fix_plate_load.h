/* ----------------------------------------------------------------------
   shearbox: fix plate/load — the loading plate of the direct shear box as one
   fix: integrates the plate's atoms (velocity Verlet, as fix nve), holds them
   in x and z (their force there is zeroed, as fix setforce 0.0 NULL 0.0), and
   gives every one of them the same vertical force, the plate's mean force plus
   a load per atom (as fix aveforce NULL value NULL), so the plate moves as one
   rigid body under a constant or variable load.

     fix ID group plate/load value        value: N per atom, or v_name (equal)

   Why one fix and not three: each of the three built-in fixes walks over every
   atom of the box to find the plate's few dozen. This one keeps the plate's
   local indices, rebuilt whenever LAMMPS may have reordered the atoms (before
   each neighbour list build), and does the arithmetic of the three in the same
   order, so a deck gives the same numbers, bit for bit, with either.

   Global vector (3): the plate's total force before it is changed, x, y, z:
   [1] the horizontal force the specimen puts on the plate, [2] its vertical
   reaction to the load.
------------------------------------------------------------------------- */

#ifndef SHEARBOX_FIX_PLATE_LOAD_H
#define SHEARBOX_FIX_PLATE_LOAD_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixPlateLoad : public Fix {
 public:
  FixPlateLoad(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_neighbor() override;
  void pre_neighbor() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  double compute_vector(int) override;

 private:
  void kick();
  double load_per_atom;        // N, constant or from the variable each step
  std::string variable_name;   // empty: constant load
  int variable_index;
  double dtv, dtf;
  double original_total[3];    // the plate's force before this fix changed it
  std::vector<int> plate_atoms;   // local indices of the group's atoms
  int indexed_nlocal;

  void index_plate_atoms();
};

}    // namespace LAMMPS_NS

#endif
