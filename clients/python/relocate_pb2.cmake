# cmake -DIN=<protoc_out>/articula/NAME_pb2.py -DOUT=<pkg>/proto/NAME_pb2.py -P relocate_pb2.cmake
#
# protoc names a schema's Python module after its path: articula/stream.proto
# becomes articula.stream_pb2. The client keeps these modules in
# articula.proto (clients/python/CMakeLists.txt), so the names the generated
# code uses are rewritten: its own (which becomes the classes' __module__,
# e.g. for pickling) and those of the articula/ schemas it imports. Fails if
# the module's own name is not found (another protoc's output).
file(READ "${IN}" code)
get_filename_component(module "${IN}" NAME_WE)
set(own "'articula.${module}'")
string(FIND "${code}" "${own}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "relocate_pb2: ${IN} does not name its module ${own}; has protoc's Python output changed?")
endif()
string(REPLACE "${own}" "'articula.proto.${module}'" code "${code}")
string(REGEX REPLACE "\nfrom articula import ([A-Za-z0-9_]+_pb2)" "\nfrom articula.proto import \\1" code "${code}")
file(WRITE "${OUT}" "${code}")
