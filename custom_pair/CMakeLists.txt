# lmp_shearbox: Debian's liblammps plus shearbox's pair style gran/distance and fix plate/load.
#   cmake -S custom_pair -B build/custom_pair -DLAMMPS_SOURCE_DIR=<source folder>
# LAMMPS_SOURCE_DIR is Debian's source package of the same LAMMPS version (printed by
# custom_pair/fetch_lammps_source.sh): liblammps-dev lacks fmt/, neigh_request.h,
# fix_neigh_history.h and fix_nve_sphere.h, which are taken from its src/ folder, after the
# installed headers (headers only: the classes are the library's).
cmake_minimum_required(VERSION 3.16)
project(shearbox_engine LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(LAMMPS REQUIRED)

set(LAMMPS_SOURCE_DIR "" CACHE PATH "Debian's LAMMPS source package (for headers)")
if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/src/neigh_request.h" OR
   NOT EXISTS "${LAMMPS_SOURCE_DIR}/src/fmt/format.h")
  message(FATAL_ERROR
    "LAMMPS_SOURCE_DIR='${LAMMPS_SOURCE_DIR}' has no src/neigh_request.h or src/fmt/: "
    "pass -DLAMMPS_SOURCE_DIR=$(bash custom_pair/fetch_lammps_source.sh)")
endif()

add_executable(lmp_shearbox main.cpp pair_gran_distance.cpp fix_plate_load.cpp)
get_target_property(LAMMPS_INSTALLED_INCLUDES LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
# installed headers first, then the source package's for the ones Debian does not ship
target_include_directories(lmp_shearbox PRIVATE ${LAMMPS_INSTALLED_INCLUDES}
                                                "${LAMMPS_SOURCE_DIR}/src")
target_link_libraries(lmp_shearbox PRIVATE LAMMPS::lammps MPI::MPI_CXX)
target_compile_options(lmp_shearbox PRIVATE -Wall -Wextra)
