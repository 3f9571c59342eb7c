# Frame and trigger sources behind drivers/frame_source.h: sim/ is the
# virtual rig, replay/ a recorded session; open_source builds the configured
# one. Drivers use pipeline/core and pipeline/io (sim: pipeline/sim) only.
add_library(articula_drivers INTERFACE)
target_include_directories(articula_drivers INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(articula_drivers INTERFACE articula_core articula_io)

add_library(articula_driver_sim STATIC sim/sim_frame_source.cc)
target_link_libraries(articula_driver_sim PUBLIC articula_drivers articula_sim articula_io)

add_library(articula_driver_replay STATIC replay/session_source.cc)
target_link_libraries(articula_driver_replay PUBLIC articula_drivers articula_io Threads::Threads)

add_library(articula_sources STATIC open_source.cc)
target_link_libraries(articula_sources PUBLIC articula_driver_sim articula_driver_replay)
