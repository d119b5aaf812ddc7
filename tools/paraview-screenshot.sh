#!/usr/bin/env bash
# Renders a run with output/paraview/open_run.py in ParaView 5.11 (Debian 12), headless.
# Debian's paraview package conflicts with libvtk9-dev (apt removes the -dev package), so this
# unpacks paraview and python3-paraview into a private folder instead of installing them; the
# libraries they link against are ordinary Debian packages (installed here if missing).
#   usage: tools/paraview-screenshot.sh RUN_DIR OUT.png   [PV_ROOT, default /opt/fracture-paraview]
set -euo pipefail
run_dir=${1:?usage: $0 RUN_DIR OUT.png}
out=${2:?usage: $0 RUN_DIR OUT.png}
root=${PV_ROOT:-/opt/fracture-paraview}
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -x "$root/usr/bin/pvpython" ]; then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  deps=$(apt-cache depends paraview python3-paraview | awk '/Depends:/ && $2 !~ /^</ {print $2}' \
         | grep -v -E '^(paraview|python3-paraview)$' | sort -u)
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq xvfb xauth $deps
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get download -qq paraview python3-paraview)
  mkdir -p "$root"
  for deb in "$tmp"/*.deb; do dpkg -x "$deb" "$root"; done
  rm -rf "$tmp"
fi
export LD_LIBRARY_PATH="$root/usr/lib/x86_64-linux-gnu:$root/usr/lib/x86_64-linux-gnu/paraview-5.11${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PYTHONPATH="$root/usr/lib/python3/dist-packages:$root/usr/lib/x86_64-linux-gnu/paraview-5.11/site-packages"
RUN_DIR="$run_dir" xvfb-run -a -s "-screen 0 1280x1024x24" "$root/usr/bin/pvpython" \
  "$here/output/paraview/open_run.py" --screenshot "$out"
echo "wrote $out"
