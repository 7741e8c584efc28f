#!/usr/bin/env bash
# Fetch Debian's own source package of the installed LAMMPS, for the headers that
# liblammps-dev does not ship (fmt/, neigh_request.h, ...). Nothing is written to the
# system's apt configuration and nothing lands in the repository: the source is unpacked
# into a cache folder, printed on stdout when done.
#
# usage: fetch_lammps_source.sh [CACHE_DIR]   (default: ${XDG_CACHE_HOME:-~/.cache}/shearbox)
set -euo pipefail

cache="${1:-${XDG_CACHE_HOME:-$HOME/.cache}/shearbox}"
version="$(dpkg-query -W -f='${source:Version}' liblammps-dev 2>/dev/null || true)"
if [ -z "$version" ]; then
  echo "fetch_lammps_source: liblammps-dev is not installed (apt-get install liblammps-dev)" >&2
  exit 1
fi
upstream="${version#*:}"; upstream="${upstream%-*}"
dest="$cache/lammps-src-$version"
marker="$dest/.complete"
if [ -f "$marker" ]; then
  echo "$dest"
  exit 0
fi

apt_dir="$cache/apt"
mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$apt_dir/parts"
# The machine's own Debian archives, as source archives: each `deb` entry of its apt
# sources becomes `deb-src` in a private copy (the system's configuration is untouched).
rm -f "$apt_dir/parts/"*
: > "$apt_dir/sources.list"
if [ -f /etc/apt/sources.list ]; then
  sed -n 's/^[[:space:]]*deb[[:space:]]/deb-src /p' /etc/apt/sources.list >> "$apt_dir/sources.list"
fi
for list in /etc/apt/sources.list.d/*.list; do
  [ -f "$list" ] && sed -n 's/^[[:space:]]*deb[[:space:]]/deb-src /p' "$list" >> "$apt_dir/sources.list"
done
for sources in /etc/apt/sources.list.d/*.sources; do
  [ -f "$sources" ] && sed 's/^Types:[[:space:]]*deb[[:space:]]*$/Types: deb-src/' "$sources" \
    > "$apt_dir/parts/$(basename "$sources")"
done
apt_opts=(-o "Dir::Etc::SourceList=$apt_dir/sources.list"
          -o "Dir::Etc::SourceParts=$apt_dir/parts"
          -o "Dir::State::Lists=$apt_dir/lists"
          -o "Dir::Cache=$apt_dir/cache"
          -o "APT::Sandbox::User=root")
# a third-party archive without sources only warns: the source fetch below is what counts
apt-get "${apt_opts[@]}" -qq update >&2 || echo "fetch_lammps_source: apt-get update reported errors (continuing)" >&2

work="$cache/download"
rm -rf "$work"; mkdir -p "$work"
(cd "$work" && apt-get "${apt_opts[@]}" -qq source --download-only "lammps=$version" >&2)
tarball="$(ls "$work"/lammps_"$upstream"*.orig.tar.* | head -n 1)"
rm -rf "$dest"; mkdir -p "$dest"
# Only src/ (headers and this version's own sources) and doc/src/ (its manual) are
# needed; one pattern matches both (tar reports a second pattern as unmatched).
tar -xf "$tarball" -C "$dest" --strip-components=1 --wildcards '*/src/*' >&2
rm -rf "$work"
touch "$marker"
echo "$dest"
