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

# Packing (issue 14): a plain program that prints a table (no Google Benchmark loop: one
# packing of a set is the measurement).
add_executable(pack_bench pack_bench.cpp)
target_compile_options(pack_bench PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(pack_bench PRIVATE test_support)
target_compile_definitions(pack_bench PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")

# Fewer rays for the same print (issue 12): shortened rays and adaptive sampling against a
# 4096-ray reference; a plain program that prints a table.
add_executable(rays_bench rays_bench.cpp)
target_compile_options(rays_bench PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(rays_bench PRIVATE test_support TBB::tbb)
target_compile_definitions(rays_bench PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")

# Texel-resolution shading of a texture (issue 13): a plain program that prints a table, one
# process per case so that each peak RSS is its own.
add_executable(texel_bench texel_bench.cpp)
target_compile_options(texel_bench PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(texel_bench PRIVATE test_support)
target_compile_definitions(texel_bench PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")

# The PostgreSQL store's worker loop (issue 17): claim latency after a NOTIFY and jobs per
# second with several workers, on a throwaway cluster (the store tests' fixture).
add_executable(store_bench store_bench.cpp ../server/support/pg_cluster.cpp
  ../server/support/sample_job.cpp)
target_compile_options(store_bench PRIVATE ${COUNTERSHADE_WARNINGS})
target_include_directories(store_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/server)
target_link_libraries(store_bench PRIVATE countershade::server test_support)

# Whether the texture output's score is detail or fitted noise: scored against an independent
# occlusion (issue 13).
add_executable(texel_noise_check texel_noise_check.cpp)
target_compile_options(texel_noise_check PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(texel_noise_check PRIVATE test_support)
target_compile_definitions(texel_noise_check PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")

# Textured previews against per-vertex ones on the bunny (issue 13): render times and the
# preview inputs a job keeps; a plain program that prints a table.
add_executable(preview_bench preview_bench.cpp)
target_compile_options(preview_bench PRIVATE ${COUNTERSHADE_WARNINGS})
target_link_libraries(preview_bench PRIVATE test_support TBB::tbb)
target_compile_definitions(preview_bench PRIVATE COUNTERSHADE_SHARED_MESHES="${COUNTERSHADE_SHARED_MESHES}")
