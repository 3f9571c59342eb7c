# Frame and trigger sources behind drivers/frame_source.h. Only the interface
# exists so far; v4l2/, usb_trigger/, replay/ and sim/ arrive with their issues.
add_library(articula_drivers INTERFACE)
target_include_directories(articula_drivers INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(articula_drivers INTERFACE articula_core)
