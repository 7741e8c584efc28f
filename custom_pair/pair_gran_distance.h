/* -*- c++ -*- ----------------------------------------------------------
   shearbox: pair style gran/distance, the distance conversion of
   Maru & Yoshida (2019) for 2D discs, with a literal reading of their
   spring conversion as an option. See custom_pair/README.md.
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
  void *extract(const char *, int &) override;

 protected:
  enum { TANGENTIAL_DISTANCE, TANGENTIAL_SPRING_LITERAL };
  enum { MASS_NEIGHBOR, MASS_REDUCED };

  // positional parameters
  double kn, ks;    // spring constants (force/length)
  double hn, hs;    // damping ratios
  double mu;        // Coulomb coefficient
  // keywords
  int tangential_model;
  int mass_model;
  double xi;              // coefficient of m/dt in eq. (7)
  double cohesion;        // C (force)
  double cutoff_user;     // largest contact distance, 0 = from current radii
  std::string wall_group; // atoms treated as walls (see README), empty = none

  // derived
  double cn_factor, cs_factor;    // 2 h sqrt(k): dashpot = factor * sqrt(m_eff)
  int wall_bit;
  double cutoff_global;           // used by init_one
  double count_contacts, count_sliding;    // this step, this rank

  // forces of one contact, both sides (see compute())
  struct Contact {
    double fn;       // normal force on i along n (negative = compression)
    double fs_i;     // tangential force on i along s
    double fs_j;     // tangential force on j along s' = -s
    int slide_i, slide_j;
  };
  inline void contact_forces(int i, int j, double nx, double ny, double delta,
                             double dt, Contact &c) const;

  void allocate();
};

}    // namespace LAMMPS_NS

#endif
#endif
