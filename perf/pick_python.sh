# Sourced by perf/*.sh: the first Python that has numpy and matplotlib
# (/usr/bin/python3 from Debian here; the GPU machine's own python3 there).
for py in ${CNTDEM_PYTHON:-} /usr/bin/python3 python3; do
  if "$py" -c "import numpy, matplotlib" 2>/dev/null; then PY=$py; break; fi
done
[[ -n "${PY:-}" ]] || { echo "perf: no Python with numpy and matplotlib (run scripts/setup.sh)" >&2; exit 1; }
