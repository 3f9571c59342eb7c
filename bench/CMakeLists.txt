# Google Benchmark micro benchmarks; numbers are recorded in docs/PERFORMANCE.md.
find_package(benchmark REQUIRED)
add_executable(articula_bench_reconstruct bench_reconstruct.cc)
target_link_libraries(articula_bench_reconstruct PRIVATE articula_triangulate articula_mesh articula_io articula_sim
  benchmark::benchmark)
target_compile_definitions(articula_bench_reconstruct PRIVATE ARTICULA_SHARED_DIR="${ARTICULA_SHARED_DIR}")

add_executable(articula_bench_session bench_session.cc)
target_link_libraries(articula_bench_session PRIVATE articula_reconstruct articula_sim benchmark::benchmark)
target_include_directories(articula_bench_session PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(articula_bench_sim bench_sim.cc)
target_link_libraries(articula_bench_sim PRIVATE articula_sim articula_codec benchmark::benchmark)
target_include_directories(articula_bench_sim PRIVATE ${PROJECT_SOURCE_DIR})

# articulad as a process under load (a harness printing JSON, not Google Benchmark).
add_executable(articula_bench_daemon bench_daemon.cc)
target_link_libraries(articula_bench_daemon PRIVATE articula_stream_client articula_proto PkgConfig::ZMQ)
target_include_directories(articula_bench_daemon PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(articula_bench_daemon articulad articula)

add_executable(articula_bench_register bench_register.cc)
target_link_libraries(articula_bench_register PRIVATE articula_register articula_sim articula_codec articula_triangulate
  benchmark::benchmark)
target_include_directories(articula_bench_register PRIVATE ${PROJECT_SOURCE_DIR})

# Speech alignment: speed on one utterance, memory on long recordings.
add_executable(articula_bench_align bench_align.cc)
target_link_libraries(articula_bench_align PRIVATE articula_speech benchmark::benchmark)
target_include_directories(articula_bench_align PRIVATE ${PROJECT_SOURCE_DIR})

# The trainer on a synthetic registered sequence (a harness printing JSON).
add_executable(articula_bench_train bench_train.cc)
target_link_libraries(articula_bench_train PRIVATE articula_model)
target_include_directories(articula_bench_train PRIVATE ${PROJECT_SOURCE_DIR})

# The viseme topic: one registered frame projected into a viseme space.
add_executable(articula_bench_viseme bench_viseme.cc)
target_link_libraries(articula_bench_viseme PRIVATE articula_model benchmark::benchmark)
target_include_directories(articula_bench_viseme PRIVATE ${PROJECT_SOURCE_DIR})

# Synthesis: the trajectory solve, the paper's path, 10 s of speech to a .glb.
add_executable(articula_bench_animate bench_animate.cc)
target_link_libraries(articula_bench_animate PRIVATE articula_synth benchmark::benchmark)
target_include_directories(articula_bench_animate PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(articula_bench_transfer bench_transfer.cc)
target_link_libraries(articula_bench_transfer PRIVATE articula_transfer articula_sim benchmark::benchmark)
target_include_directories(articula_bench_transfer PRIVATE ${PROJECT_SOURCE_DIR})
