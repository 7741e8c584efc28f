/* -*- c++ -*- ----------------------------------------------------------
   shearbox: pair style gran/distance, the contact laws of Maru & Yoshida
   (2019) for 2D discs: the distance conversion, the incremental
   (Cundall-Strack) spring with contact history, and a literal reading of
   their spring conversion; a linear or a 3/2-power normal spring.
   See custom_pair/README.md.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(gran/distance,PairGranDistance);
// clang-format on
#else

#ifndef SHEARBOX_PAIR_GRAN_DISTANCE_H
#define SHEARBOX_PAIR_GRAN_DISTANCE_H

#include "pair.h"

#include <string>

namespace LAMMPS_NS {

class PairGranDistance : public Pair {
 public:
  PairGranDistance(class LAMMPS *);
  ~PairGranDistance() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void transfer_history(double *, double *) override;

  // ID of the fix NEIGH_HISTORY that holds the tangential springs; fixed, so that a
  // restart file written by one process hands the springs to the next one
  static const char *const HISTORY_FIX_ID;

 protected:
  enum { TANGENTIAL_DISTANCE, TANGENTIAL_SPRING_LITERAL, TANGENTIAL_SPRING };
  enum { NORMAL_LINEAR, NORMAL_POWER15 };
  enum { MASS_NEIGHBOR, MASS_REDUCED };

  // positional parameters
  double kn, ks;    // spring constants (force/length, or force/length^1.5 under power15)
  double hn, hs;    // damping ratios
  double mu;        // Coulomb coefficient
  // keywords
  int tangential_model;
  int normal_model;
  int mass_model;
  double xi;              // coefficient of m/dt in eq. (7)
  double cohesion;        // C (force)
  double cutoff_user;     // largest contact distance, 0 = from current radii
  std::string wall_group; // atoms treated as walls in eq. (7) (see README), empty = none
  std::string smooth_group;    // frictionless atoms: no tangential force at their contacts

  // derived
  double cn_factor, cs_factor;    // dashpot = factor * sqrt(m_eff) (* delta^1/4 under power15)
  double ks_tangent;              // spring stiffness factor: ks, or 1.5 ks under power15
  int wall_bit;
  int smooth_bit;
  int history;                    // 1 if contacts keep a tangential spring
  double cutoff_global;           // used by init_one
  int neighprev;                  // single(): where the last search for j ended

  class Fix *fix_history;         // FixNeighHistory (or its placeholder FixDummy)
  int fix_history_is_dummy;

  // forces of one contact, both sides (see compute())
  struct Contact {
    double fn;       // normal force on i along n (negative = compression)
    double fs_i;     // tangential force on i along s
    double fs_j;     // tangential force on j along s' = -s
    int slide_i, slide_j;
  };
  template <int TANGENTIAL, int NORMAL>
  inline void contact_forces(int i, int j, double nx, double ny, double delta, double dt,
                             double *spring, int update, Contact &c) const;
  template <int TANGENTIAL, int NORMAL> void eval();
  template <int TANGENTIAL, int NORMAL>
  void single_contact(int i, int j, double nx, double ny, double delta, double *spring,
                      Contact &c) const;
  double *spring_of(int i, int j);

  void allocate();
};

}    // namespace LAMMPS_NS

#endif
#endif
