#!/usr/bin/env bash
# What each k-d tree library costs before it runs: compile time of one translation unit that uses it, and
# the Debian packages it brings in. Prints markdown; called by scripts/bench kdtree.
#   tests/bench/kdtree_build_cost.sh REPO_ROOT
set -euo pipefail
root="$1"
cxx="${CXX:-c++}"
dir="$root/tests/bench/compile_cost"
flags=(-std=c++20 -O2 -Wall -Wextra -isystem /usr/include/eigen3 -I "$root/include")

# Best of 2 compiles in CPU seconds (user + sys: on a shared machine wall time mostly measures the other
# jobs), without ccache (the compiler is called directly), object thrown away.
compile_s() {
  local best="" t
  for _ in 1 2; do
    t=$( { TIMEFORMAT='%3U %3S'; time "$cxx" "${flags[@]}" "$@" -c -o /dev/null; } 2>&1 | tail -1)
    best=$(awk -v t="$t" -v best="$best" 'BEGIN { split(t, a, " "); d = a[1] + a[2]; if (best == "" || d < best) best = d; printf "%.2f", best }')
  done
  echo "$best"
}
lines() { "$cxx" "${flags[@]}" "$@" -E 2>/dev/null | wc -l; }

echo "Compile cost: \`$cxx ${flags[*]} -c\` (no ccache), CPU seconds (user + sys), best of 2; $($cxx --version | head -1)."
echo
echo "| translation unit | compile CPU s | preprocessed lines |"
echo "|---|---:|---:|"
for tu in baseline meshreel_kdtree_user nanoflann_direct; do
  echo "| \`compile_cost/$tu.cpp\` | $(compile_s "$dir/$tu.cpp") | $(lines "$dir/$tu.cpp") |"
done
echo "| \`src/core/geometry/kdtree.cpp\` (compiled once, in core) | $(compile_s "$root/src/core/geometry/kdtree.cpp") | $(lines "$root/src/core/geometry/kdtree.cpp") |"
if pkg-config --exists flann 2>/dev/null; then
  read -r -a fl <<<"$(pkg-config --cflags flann | sed 's/-I/-isystem /g')"
  echo "| \`compile_cost/flann_direct.cpp\` | $(compile_s "${fl[@]}" "$dir/flann_direct.cpp") | $(lines "${fl[@]}" "$dir/flann_direct.cpp") |"
else
  echo "| \`compile_cost/flann_direct.cpp\` | FLANN absent | |"
fi
echo

# Installed size of a package list, KiB: dpkg's figure for installed packages, the archive's otherwise.
installed_kib() {
  local total=0 s p
  for p in "$@"; do
    s=$(dpkg-query -W -f='${Installed-Size}' "$p" 2>/dev/null || true)
    [ -n "$s" ] || s=$(apt-cache show --no-all-versions "$p" 2>/dev/null | awk '/^Installed-Size:/ { print $2; exit }')
    total=$((total + ${s:-0}))
  done
  echo "$total"
}

# libflann-dev's closure: what installing it adds to this machine. Before it is installed, apt's simulation
# says; once installed, apt's own history of that install does (a simulated autoremove would miss packages
# that other installed packages merely recommend).
if dpkg-query -W -f='${Status}' libflann-dev 2>/dev/null | grep -q "install ok installed"; then
  mapfile -t flann_pkgs < <(awk '/^Commandline:.*install.*libflann-dev/ { f = 1; next }
                                  f && /^Install:/ { sub(/^Install: /, ""); gsub(/ \([^)]*\)/, ""); gsub(/, /, "\n"); print; exit }' \
                                 /var/log/apt/history.log 2>/dev/null)
  flann_src="packages apt installed with libflann-dev (/var/log/apt/history.log)"
else
  mapfile -t flann_pkgs < <(apt-get -s install --no-install-recommends libflann-dev 2>/dev/null | awk '/^Inst / { print $2 }')
  flann_src="\`apt-get -s install --no-install-recommends libflann-dev\`"
fi
mapfile -t nano_pkgs < <(apt-get -s install --no-install-recommends libnanoflann-dev 2>/dev/null | awk '/^Inst / { print $2 }')
nano_pkgs+=(libnanoflann-dev)

flann_kib=$(installed_kib "${flann_pkgs[@]}")
nano_kib=$(installed_kib "${nano_pkgs[@]}")
hdr_kib=$(( $(stat -c %s /usr/include/nanoflann.hpp) / 1024 ))
echo "Install cost on Debian $(cat /etc/debian_version 2>/dev/null) (Installed-Size from dpkg/apt; closure = $flann_src)."
echo
echo "| package | packages in closure | installed MiB | notes |"
echo "|---|---:|---:|---|"
printf '| libnanoflann-dev | %d | %.1f | one header, nanoflann.hpp = %d KiB; the rest is its docs and examples |\n' \
  "${#nano_pkgs[@]}" "$(awk -v k="$nano_kib" 'BEGIN { print k / 1024 }')" "$hdr_kib"
big=$(printf '%s\n' "${flann_pkgs[@]}" | grep -E 'boost|hdf5|openmpi|mpi-default|fabric|ucx|pmix' | sed 's/:amd64//' | sort -u | head -8 | tr '\n' ' ')
printf '| libflann-dev | %d | %.1f | pulls %s... |\n' \
  "${#flann_pkgs[@]}" "$(awk -v k="$flann_kib" 'BEGIN { print k / 1024 }')" "$big"
printf '\nRatio libnanoflann-dev / libflann-dev closure: %.3f of the installed size.\n' \
  "$(awk -v a="$nano_kib" -v b="$flann_kib" 'BEGIN { print (b > 0 ? a / b : 0) }')"
