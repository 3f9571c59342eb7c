# Frame and trigger sources behind drivers/frame_source.h. sim/ is the
# virtual rig; v4l2/, usb_trigger/ and replay/ arrive with their issues.
add_library(articula_drivers INTERFACE)
target_include_directories(articula_drivers INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(articula_drivers INTERFACE articula_core)

add_library(articula_driver_sim STATIC sim/sim_frame_source.cc)
target_link_libraries(articula_driver_sim PUBLIC articula_drivers articula_sim articula_io)

add_library(articula_driver_replay STATIC replay/session_source.cc)
target_link_libraries(articula_driver_replay PUBLIC articula_drivers articula_io Threads::Threads)

# A recorded session as 3D frames (decoded and triangulated with its own rig
# description): the offline tools' input and articulad's registration
# reference.
add_library(articula_replay_depth STATIC replay/session_depth.cc)
target_link_libraries(articula_replay_depth PUBLIC articula_drivers articula_io articula_codec articula_triangulate
  articula_sync)

# A recorded session's audio, transcript and 3D frame times, for `articula align`.
add_library(articula_replay_speech STATIC replay/session_speech.cc)
target_link_libraries(articula_replay_speech PUBLIC articula_replay_depth articula_speech)
