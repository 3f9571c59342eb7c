# Protobuf schemas shared by the pipeline, the daemon and the clients.
set(ARTICULA_PROTOS articula/calibration.proto articula/frame.proto articula/session.proto articula/stream.proto
  articula/control.proto articula/registration.proto articula/viseme_space.proto
  foxglove/RawImage.proto)
set(_srcs)
set(_hdrs)
foreach(p IN LISTS ARTICULA_PROTOS)
  get_filename_component(stem ${p} NAME_WE)
  get_filename_component(pkg ${p} DIRECTORY)
  set(out_cc ${CMAKE_CURRENT_BINARY_DIR}/${pkg}/${stem}.pb.cc)
  set(out_h ${CMAKE_CURRENT_BINARY_DIR}/${pkg}/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${out_cc} ${out_h}
    COMMAND protobuf::protoc --cpp_out=${CMAKE_CURRENT_BINARY_DIR} -I ${CMAKE_CURRENT_SOURCE_DIR} -I ${Protobuf_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/${p}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${p}
    COMMENT "protoc ${p}")
  list(APPEND _srcs ${out_cc})
  list(APPEND _hdrs ${out_h})
endforeach()
add_library(articula_proto STATIC ${_srcs} ${_hdrs})
target_include_directories(articula_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(articula_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to keep warning-clean.
target_compile_options(articula_proto PRIVATE -w)
