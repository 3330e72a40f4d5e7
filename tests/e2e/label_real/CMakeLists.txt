# mc-label on real marker data: C3D trials imported as damaged points (labels
# stripped, shuffled, 5 % dropped, 3 % ghosts), the subject calibrated from
# the same files, labeled and scored against the files' own labels. The tests
# skip without ../shared/data; figures.sh reproduces the README's figures.
# Also real BVH motion retargeted onto human41/human115 (retarget_figures.sh), and
# a trial of issue 21's development set kept in tests/data (devset_relabel_test.cc),
# and scripts/label_golden.sh compare's verdicts (label_golden_compare_test.cc).
mc_add_test(label_real DEPS mc_util)
foreach(tool mc-import mc-calibrate mc-label mc-eval mc-synth)
  if(TARGET ${tool})
    add_dependencies(label_real_c3d_relabel_test ${tool})
    add_dependencies(label_real_retargeted_motion_test ${tool})
    add_dependencies(label_real_devset_relabel_test ${tool})
  endif()
endforeach()
