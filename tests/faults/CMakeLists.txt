# Fault tests: the real countershade-server as a process, killed -9 in a loop and run out of
# disk, spoken to over loopback HTTP by Python scripts (Debian python3, standard library only).
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# Short form of the crash loop (the long form and its figures are in README).
add_test(NAME faults.crash_loop
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/crash_loop.py
                 --server $<TARGET_FILE:countershade-server> --kills 8 --seed 1)
set_tests_properties(faults.crash_loop PROPERTIES TIMEOUT 300 LABELS faults
                     COST 12)  # started early: see tests/server/CMakeLists.txt

# Needs root to mount a small tmpfs; exits 77 (skipped) otherwise.
add_test(NAME faults.disk_full
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/disk_full.py
                 --server $<TARGET_FILE:countershade-server>)
set_tests_properties(faults.disk_full PROPERTIES TIMEOUT 300 LABELS faults SKIP_RETURN_CODE 77)
