# The layout of the source tree: the include rules between folders (check_layout.py), and a
# self-test that breaks each rule on purpose in a copy of the tree and expects it reported.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layout.include_rules
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layout.py ${PROJECT_SOURCE_DIR})
add_test(NAME layout.include_rules_self_test
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layout.py --self-test)
set_tests_properties(layout.include_rules layout.include_rules_self_test PROPERTIES
  TIMEOUT 120 LABELS layout)
