find_package(GTest REQUIRED)
include(GoogleTest)

# Host-only tests (no Kokkos runtime needed).
foreach(name params io scene_errors ring_analysis generators model_presets effects bundles)
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE cntdem_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${name} PRIVATE CNTDEM_CONFIGS_DIR="${CMAKE_SOURCE_DIR}/configs")
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60)
endforeach()

# Kokkos tests: one executable each, every test instantiated for every
# backend compiled in (see backend_harness.hpp); Kokkos starts in test_main,
# which exits with 77 (skipped) in a CUDA build on a machine without a GPU.
# `make kokkos_tests` builds them all (the CUDA build's CI set).
add_custom_target(kokkos_tests)
foreach(name vdw_law bond_law neighbor_list topology periodic vdw_nearest vdw_models beam_theory two_tubes pipeline ring_short failed_run
        reference actions vibration bond_total integrators stability backend_parity
        interpenetration checkpoint nan_trap fuzz_scene output_folder precision run_safety fracture rippling substrate stress deform_box periodic_tube thermostat motion_watch)
  add_executable(test_${name} test_${name}.cpp test_main.cpp)
  target_link_libraries(test_${name} PRIVATE cntdem_core GTest::gtest)
  target_compile_definitions(test_${name} PRIVATE CNTDEM_CONFIGS_DIR="${CMAKE_SOURCE_DIR}/configs")
  # Tests that run threaded (the OpenMP instances, the OpenMP-vs-Serial parity
  # tests) take both cores of a 2-core machine: sharing them with a second
  # ctest job makes every parallel region wait for a time slice, which slowed
  # them 30 to 250 times (a suite of 12 min; alone they take seconds). The
  # others run two at a time, with OpenMP threads (started but idle) that
  # sleep rather than spin.
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-*OpenMP*"
                       PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "*OpenMP*"
                       PROPERTIES SKIP_RETURN_CODE 77 PROCESSORS 2)
  add_dependencies(kokkos_tests test_${name})
endforeach()

# With one lane per neighbour row: on a GPU the pair rules' range kernels (the nearest rule's
# direct walk), which the tests' small systems never get from the lane rule; on the host the same
# runs as above.
foreach(name vdw_nearest backend_parity)
  add_test(NAME ${name}_one_lane COMMAND test_${name} --gtest_filter=-*OpenMP*)
  set_tests_properties(${name}_one_lane PROPERTIES SKIP_RETURN_CODE 77
                       ENVIRONMENT "CNTDEM_ROW_LANES=1;OMP_WAIT_POLICY=passive")
endforeach()

# The command line as a user meets it.
add_test(NAME cli_params_reproduces_tables COMMAND cntdem params)
set_tests_properties(cli_params_reproduces_tables PROPERTIES
  PASS_REGULAR_EXPRESSION "Table 1.*2880.*25\\.4.*Table 2.*5\\.06.*10\\.17.*2\\.82.*0\\.566.*Table 3.*10\\.77.*0\\.000916.*1\\.309")
add_test(NAME cli_effects_lists_every_effect COMMAND cntdem effects)
set_tests_properties(cli_effects_lists_every_effect PROPERTIES
  PASS_REGULAR_EXPRESSION "bonds - .*formulation: one of: incremental, total.*fracture - .*requires: bonds.*tensile_strength: stress in .0.01, 1000. GPa.*vdw - .*E_vdw.*skin: length in .0.1, 1000. A.*substrate - .*E_substrate.*normal: one of: .z, -z.*local_damping - .*local_alpha.*rippling - .*requires: bonds.*critical_curvature: curvature in .0.0001, 10. 1/nm.*viscous_damping - .*viscous_rate")
# One formatting style across the sources (.clang-format): lists the files that differ.
add_test(NAME source_format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/format.sh --check)
set_tests_properties(source_format PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli_help COMMAND cntdem run --help)
set_tests_properties(cli_help PROPERTIES PASS_REGULAR_EXPRESSION "--backend.*--threads.*--out")
add_test(NAME cli_rejects_bad_scene COMMAND cntdem run ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_unit.toml --out ${CMAKE_BINARY_DIR}/cli_bad)
set_tests_properties(cli_rejects_bad_scene PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_rejects_unknown_backend COMMAND cntdem run --backend hip)
set_tests_properties(cli_rejects_unknown_backend PROPERTIES WILL_FAIL TRUE)
# a bad GPU tuning variable is named, with what it allows, before the run writes anything
add_test(NAME cli_rejects_bad_row_lanes COMMAND cntdem run --out ${CMAKE_BINARY_DIR}/cli_bad_lanes)
set_tests_properties(cli_rejects_bad_row_lanes PROPERTIES ENVIRONMENT "CNTDEM_ROW_LANES=7"
                     PASS_REGULAR_EXPRESSION "CNTDEM_ROW_LANES = '7': allowed 1, 2, 4, 8, 16 or 32")
add_test(NAME cli_generate_with_set_override
         COMMAND cntdem generate ${CMAKE_SOURCE_DIR}/configs/bundle.toml --set generator.elements=1200 --set generator.seed=3)
set_tests_properties(cli_generate_with_set_override PROPERTIES
  PASS_REGULAR_EXPRESSION "elements: 1200.*box: \\[0, 143.5.*p.*generator: bundle, requested 1200, seed 3")
add_test(NAME cli_rejects_bad_set COMMAND cntdem generate ${CMAKE_SOURCE_DIR}/configs/film.toml --set generator.elemnts=5)
set_tests_properties(cli_rejects_bad_set PROPERTIES WILL_FAIL TRUE)

# A run writes its pictures next to its checkpoint (the main job's promise:
# outputs and pictures; the picture step once failed on the two .h5 files).
add_test(NAME cli_run_writes_pictures
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/cli_pictures' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/stretch.toml' --quiet --out '${CMAKE_BINARY_DIR}/cli_pictures' 2>&1; cd '${CMAKE_BINARY_DIR}/cli_pictures' && test -s checkpoint.h5 && test -s trajectory.h5 && test -s energy_history.png && test -s configuration.png && echo 'pictures: ok'")
set_tests_properties(cli_run_writes_pictures PROPERTIES PASS_REGULAR_EXPRESSION "pictures: ok" FAIL_REGULAR_EXPRESSION "picture step failed")

# A restart from a checkpoint that is not there: a clear message, non-zero exit.
add_test(NAME cli_restart_refuses_missing_checkpoint
  COMMAND /bin/sh -c "out=$('$<TARGET_FILE:cntdem>' run --restart '${CMAKE_BINARY_DIR}/no_such_checkpoint.h5' --quiet --no-plots --out '${CMAKE_BINARY_DIR}/cli_restart' 2>&1); rc=$?; echo \"$out\"; [ $rc -ne 0 ] && echo \"$out\" | grep -q 'no_such_checkpoint.h5: does not exist'")
# Checkpoint, restart without the scene, and refused bad checkpoints through the CLI.
add_test(NAME cli_restart COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_restart.sh $<TARGET_FILE:cntdem>)
set_tests_properties(cli_restart PROPERTIES PASS_REGULAR_EXPRESSION "cli restart: ok")
# Real signals, a full disk, a file size limit, two runs into one folder, a planted link.
add_test(NAME cli_run_safety COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_run_safety.sh $<TARGET_FILE:cntdem>)
set_tests_properties(cli_run_safety PROPERTIES PASS_REGULAR_EXPRESSION "cli run safety: ok" TIMEOUT 300
                     ENVIRONMENT "OMP_WAIT_POLICY=passive")

# The accuracy study (perf/accuracy) in its quick mode, end to end: every
# observable, a few knob settings, the tables and pictures, then a check that
# the outputs exist, their errors are finite, each Pareto front is non-empty and
# the paper baseline gives the physics it is known to give.
add_test(NAME study_accuracy_quick
  COMMAND /bin/sh -c "/usr/bin/python3 '${CMAKE_SOURCE_DIR}/perf/accuracy/accuracy.py' --quick --cntdem '$<TARGET_FILE:cntdem>' --out '${CMAKE_BINARY_DIR}/accuracy-quick' && /usr/bin/python3 '${CMAKE_SOURCE_DIR}/perf/accuracy/check_outputs.py' '${CMAKE_BINARY_DIR}/accuracy-quick'")
set_tests_properties(study_accuracy_quick PROPERTIES TIMEOUT 900 PROCESSORS 2 LABELS study)

# The CUDA build runs a scene on the GPU from the command line; the run record
# names the backend and the card. Skipped where CUDA finds no GPU.
if(CNTDEM_HAS_CUDA)
  add_test(NAME cli_runs_on_cuda COMMAND cntdem run ${CMAKE_SOURCE_DIR}/configs/stretch.toml --backend cuda --no-plots
           --out ${CMAKE_BINARY_DIR}/cli_cuda)
  set_tests_properties(cli_runs_on_cuda PROPERTIES
    PASS_REGULAR_EXPRESSION "element-steps/s: .* on cuda"
    SKIP_REGULAR_EXPRESSION "CUDA finds no usable GPU")
endif()

# The benchmarks of perf/ in their quick mode, so a change of keys or outputs
# cannot silently break them (their numbers are not checked here: speed is
# measured in perf/, not in tests). Each must write its table with no failed run.
set(bench_args_bench_backends "--quick --backends serial,openmp")
set(bench_args_scaling "--quick --backend openmp")
set(bench_args_speed_targets "--quick --backend openmp")
foreach(bench bench_backends scaling speed_targets)
  add_test(NAME perf_${bench}_quick
    COMMAND /bin/sh -c "CNTDEM_BIN='$<TARGET_FILE:cntdem>' bash '${CMAKE_SOURCE_DIR}/perf/${bench}.sh' ${bench_args_${bench}} --out '${CMAKE_BINARY_DIR}/perf-quick' 2>&1")
  set_tests_properties(perf_${bench}_quick PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS perf
    FAIL_REGULAR_EXPRESSION "failed|Traceback|error:")
endforeach()

# Hostile and unlucky input through the command line: odd folder
# names run no shell and keep their pictures; empty names, a newline in --set,
# a FIFO scene and a --mib beyond free memory are refused; scene.toml reruns.
add_test(NAME cli_safety COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_safety.sh $<TARGET_FILE:cntdem> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_safety PROPERTIES PASS_REGULAR_EXPRESSION "cli safety: ok" TIMEOUT 300)

# LAMMPS itself reads the last frame of trajectory.dump (read_dump ... box yes
# add keep): ids 1..n, the frame's box, positions equal to trajectory.h5's to
# 1e-8 relative. Skipped where no LAMMPS binary is installed (scripts/test.sh
# installs Debian's lammps).
add_test(NAME cli_lammps_dump COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_lammps_dump.sh $<TARGET_FILE:cntdem>)
set_tests_properties(cli_lammps_dump PROPERTIES PASS_REGULAR_EXPRESSION "cli lammps dump: ok" SKIP_RETURN_CODE 77
                     ENVIRONMENT "OMP_WAIT_POLICY=passive")
# The rippling scene end to end: its picture, and the final curvature on the law's curve.
add_test(NAME scene_bending_rippling
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/scene_bending' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/bending_rippling.toml' --quiet --threads 1 --out '${CMAKE_BINARY_DIR}/scene_bending' >/dev/null 2>&1; cd '${CMAKE_BINARY_DIR}/scene_bending' && test -s moment_curvature.png && python3 -c \"import json; a = json.load(open('run.json'))['analysis']; d = a['relative_difference']; print('curvature off the law by', d); assert abs(d) < 1e-3 and a['final_curvature_per_nm'] > 2 * a['critical_curvature_per_nm']\" && echo 'bending: ok'")
set_tests_properties(scene_bending_rippling PROPERTIES PASS_REGULAR_EXPRESSION "bending: ok")
# The substrate scene end to end: the tube's adhesion per length is the law's minimum.
add_test(NAME scene_substrate_adhesion
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/scene_substrate' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/substrate_adhesion.toml' --quiet --threads 1 --no-plots --out '${CMAKE_BINARY_DIR}/scene_substrate' >/dev/null 2>&1; cd '${CMAKE_BINARY_DIR}/scene_substrate' && python3 -c \"import json; s = json.load(open('run.json'))['substrate']; a, b = s['energy_per_length_in_range_eV_per_nm'], s['law_minimum_energy_per_length_eV_per_nm']; print('adhesion', a, 'law', b); assert s['elements_in_range'] == 41 and abs(a / b - 1) < 1e-9 and -2.90 < b < -2.88\" && echo 'substrate: ok'")
set_tests_properties(scene_substrate_adhesion PROPERTIES PASS_REGULAR_EXPRESSION "substrate: ok")
# The film of box-spanning tubes end to end: its modulus is the tubes' E times their area fraction
# of the box's yz section (2288.3 GPa x 16 x 324.93 A^2 / (191.352 A x 41.428 A) = 1500.7 GPa), it
# fails in tension (a peak, every break in tension, each tube broken) and writes its picture.
add_test(NAME scene_film_tension
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/scene_film_tension' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/film_tension.toml' --quiet --threads 2 --out '${CMAKE_BINARY_DIR}/scene_film_tension' >/dev/null 2>&1; cd '${CMAKE_BINARY_DIR}/scene_film_tension' && test -s stress_strain.png && python3 -c \"import json; r = json.load(open('run.json')); t, f = r['tension'], r['fracture']; print('modulus', t['modulus_GPa'], 'strength', t['strength_GPa'], 'breaks', f['broken_bonds']); assert abs(t['modulus_GPa'] / 1500.7 - 1) < 0.01 and 5 < t['strength_GPa'] < 20 and f['broken_bonds'] >= 16 and len({b['bond'] // 40 for b in f['breaks']}) == 16 and all(b['mode'] == 'tension' for b in f['breaks'])\" && echo 'film tension: ok'")
set_tests_properties(scene_film_tension PROPERTIES PASS_REGULAR_EXPRESSION "film tension: ok")
# A thermal run is the same on 1 and 2 threads: the noise is keyed by (seed, element, step).
add_test(NAME scene_thermal_chain_threads
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/scene_thermal_1' '${CMAKE_BINARY_DIR}/scene_thermal_2' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/thermal_chain.toml' --quiet --threads 1 --no-plots --set 'stage[0].steps=3000' --out '${CMAKE_BINARY_DIR}/scene_thermal_1' >/dev/null 2>&1 && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/thermal_chain.toml' --quiet --threads 2 --no-plots --set 'stage[0].steps=3000' --out '${CMAKE_BINARY_DIR}/scene_thermal_2' >/dev/null 2>&1 && cmp '${CMAKE_BINARY_DIR}/scene_thermal_1/thermo.log' '${CMAKE_BINARY_DIR}/scene_thermal_2/thermo.log' && echo 'threads: same bits'")
set_tests_properties(scene_thermal_chain_threads PROPERTIES PASS_REGULAR_EXPRESSION "threads: same bits" PROCESSORS 2)
# The network scene end to end, small and short: the bath heats it towards 300 K and the bundle
# analysis writes its thermo columns, its record and both pictures.
add_test(NAME scene_network_small
  COMMAND /bin/sh -c "rm -rf '${CMAKE_BINARY_DIR}/scene_network' && '$<TARGET_FILE:cntdem>' run '${CMAKE_SOURCE_DIR}/configs/network_300K.toml' --quiet --threads 2 --set generator.elements=4000 --set generator.tube_elements=100 --set 'stage[0].steps=3000' --out '${CMAKE_BINARY_DIR}/scene_network' >/dev/null 2>&1; cd '${CMAKE_BINARY_DIR}/scene_network' && test -s network.png && test -s bundles.png && grep -q 'bundled_fraction' thermo.log && python3 -c \"import json; r = json.load(open('run.json')); a, t = r['analysis'], r['thermostat']; print('tubes', a['tubes'], 'samples', a['samples'], 'T', t['final_translational_K']); assert a['type'] == 'bundles' and a['tubes'] == 40 and a['samples'] == 7 and len(a['final']['bundle_of_tube']) == 40 and 150 < t['final_translational_K'] < 400\" && echo 'network: ok'")
set_tests_properties(scene_network_small PROPERTIES PASS_REGULAR_EXPRESSION "network: ok" PROCESSORS 2)
