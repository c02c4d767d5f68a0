#!/usr/bin/env bash
# The README's two commands:
#   scripts/quickstart.sh          install what is missing, build (Release), run the main job
#   scripts/quickstart.sh --test   install what is missing, build (Release), run every test (ctest)
set -euo pipefail
cd "$(dirname "$0")/.."

mode=main
case "${1:-}" in
  "") ;;
  --test) mode=test ;;
  *) echo "usage: scripts/quickstart.sh [--test]" >&2; exit 2 ;;
esac

scripts/install-deps.sh
cmake --preset release
cmake --build --preset release

if [ "$mode" = test ]; then
  ctest --preset release
  exit 0
fi

# The main job: both paper scenarios with LSTM-MPC, NIO-MPC, CV-MPC and oracle-MPC.
# simulate writes into results.partial and replaces results only when the run is complete.
build/bin/safelane simulate --scenario all --variant all --out results
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 scripts/plot_results.py results
else
  echo "figures skipped: /usr/bin/python3 has no matplotlib (sudo apt-get install python3-matplotlib," \
       "then /usr/bin/python3 scripts/plot_results.py results)"
fi
echo "results in $(pwd)/results (summary.json, <scenario>/<variant>/*.csv, <scenario>/figures/*.png)"
