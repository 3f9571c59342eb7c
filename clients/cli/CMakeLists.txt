add_library(articula_cli_lib STATIC args.cc reconstruct_job.cc)
target_link_libraries(articula_cli_lib PUBLIC articula_codec articula_triangulate articula_mesh articula_io)

add_executable(articula main.cc reconstruct_command.cc demo_command.cc inspect_command.cc)
target_link_libraries(articula PRIVATE articula_cli_lib articula_sim)
