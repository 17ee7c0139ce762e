# Google Benchmark programs: rays (ao_bench), the whole pipeline stage by stage
# (pipeline_bench) and every heat blur of a job, conjugate gradients beside the default solver
# (blur_bench). They print figures; no pass or fail.
find_package(benchmark REQUIRED)
foreach(name ao_bench blur_bench pipeline_bench)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE ${COUNTERSHADE_WARNINGS})
  target_link_libraries(${name} PRIVATE test_support benchmark::benchmark embree TBB::tbb)
  target_compile_definitions(${name} PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}"
    COUNTERSHADE_CLI="$<TARGET_FILE:countershade>")
  add_dependencies(${name} countershade)
endforeach()
