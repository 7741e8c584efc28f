/* ----------------------------------------------------------------------
   lmp_shearbox: the LAMMPS executable of Debian's liblammps with shearbox's
   pair style gran/distance and fix plate/load added. It takes exactly lmp's command line
   (-in, -var, -log, -screen, -echo, ... and MPI via mpirun).

   Debian's LAMMPS has no PLUGIN package, so the style is registered by
   inserting its creator into the public map Force::pair_map before the
   input is read.

   -h / -help: the library prints its help (from the list of styles it was
   compiled with) inside the LAMMPS constructor and exits there, before any
   style can be registered. So the help is captured into a temporary file,
   and at exit the "Pair styles" section is printed again from Force's
   pair_map of a help-less instance, which holds gran/distance too.
------------------------------------------------------------------------- */

#include "fix_plate_load.h"
#include "force.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "pair_gran_distance.h"

#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

using namespace LAMMPS_NS;

namespace {

Pair *create_gran_distance(LAMMPS *lmp)
{
  return new PairGranDistance(lmp);
}

Fix *create_plate_load(LAMMPS *lmp, int narg, char **arg)
{
  return new FixPlateLoad(lmp, narg, arg);
}

void register_styles(LAMMPS *lammps)
{
  (*lammps->force->pair_map)["gran/distance"] = &create_gran_distance;
  (*lammps->modify->fix_map)["plate/load"] = &create_plate_load;
}

// ---- help ------------------------------------------------------------------

FILE *help_capture = nullptr;      // where the library's help went
int help_stdout = -1;              // the real stdout while it is captured
std::vector<std::string> pair_styles;    // every pair style lmp_shearbox has

// style names laid out in 16-character columns on 80-character lines, lower-case
// names only (upper-case ones are internal), as LAMMPS's own help does
std::string style_columns(const std::vector<std::string> &names)
{
  std::string out;
  int pos = 80;
  for (const auto &name : names) {
    if (name.empty() || isupper(static_cast<unsigned char>(name[0]))) continue;
    const int len = static_cast<int>(name.size());
    int width = 16;
    while (width < len + 1 && width < 80) width += 16;
    if (len >= 64) width = 80;
    if (pos + len > 80) {
      out += "\n";
      pos = 0;
    }
    out += name;
    out += std::string(width - len, ' ');
    pos += width;
  }
  return out;
}

// at exit: the captured help, with its pair-style section replaced
void print_help()
{
  if (help_capture == nullptr) return;
  fflush(stdout);
  dup2(help_stdout, STDOUT_FILENO);
  rewind(help_capture);
  std::string text;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), help_capture)) > 0) text.append(buffer, n);
  fclose(help_capture);
  help_capture = nullptr;

  const std::string head = "* Pair styles:\n";
  const size_t start = text.find(head);
  if (start != std::string::npos && !pair_styles.empty()) {
    const size_t body = start + head.size();
    size_t end = text.find("\n\n", body);
    if (end == std::string::npos) end = text.size();
    text = text.substr(0, body) + style_columns(pair_styles) + text.substr(end);
  }
  fwrite(text.data(), 1, text.size(), stdout);
  fflush(stdout);
}

bool wants_help(int argc, char **argv)
{
  for (int i = 1; i < argc; i++)
    if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "-help") == 0) return true;
  return false;
}

// the pair styles of a LAMMPS instance with ours registered (no input, no output)
std::vector<std::string> all_pair_styles(char *exe)
{
  char arg_log[] = "-log", arg_none[] = "none", arg_screen[] = "-screen", arg_none2[] = "none",
       arg_nocite[] = "-nocite";
  char *args[] = {exe, arg_log, arg_none, arg_screen, arg_none2, arg_nocite, nullptr};
  auto *lammps = new LAMMPS(6, args, MPI_COMM_WORLD);
  register_styles(lammps);
  std::vector<std::string> names;
  for (const auto &entry : *lammps->force->pair_map) names.push_back(entry.first);
  delete lammps;
  std::sort(names.begin(), names.end());
  return names;
}

}    // namespace

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);

  if (wants_help(argc, argv)) {
    int me = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &me);
    if (me == 0) {
      pair_styles = all_pair_styles(argv[0]);
      fflush(stdout);
      help_capture = tmpfile();
      if (help_capture) {
        help_stdout = dup(STDOUT_FILENO);
        dup2(fileno(help_capture), STDOUT_FILENO);
        atexit(print_help);
      }
    }
  }

  auto *lammps = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  register_styles(lammps);
  lammps->input->file();
  delete lammps;

  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  return 0;
}
