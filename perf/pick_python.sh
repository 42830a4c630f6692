# Sourced by perf/*.sh: the first Python that has numpy and matplotlib
# (/usr/bin/python3 from Debian here; the GPU machine's own python3 there).
# Without matplotlib anywhere, a Python with numpy is taken: the benchmarks
# then write their JSON and Markdown and say that the PNG was left out
# (`perf/replot.py RESULT.json` draws it later on a machine that has it).
for py in ${CNTDEM_PYTHON:-} /usr/bin/python3 python3; do
  if "$py" -c "import numpy, matplotlib" 2>/dev/null; then PY=$py; break; fi
done
if [[ -z "${PY:-}" ]]; then
  for py in ${CNTDEM_PYTHON:-} python3 /usr/bin/python3; do
    if "$py" -c "import numpy" 2>/dev/null; then PY=$py; break; fi
  done
fi
[[ -n "${PY:-}" ]] || { echo "perf: no Python with numpy (run scripts/setup.sh)" >&2; exit 1; }
