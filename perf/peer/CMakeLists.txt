# The llvmpipe peer (perf/peer/README.md). Needs Debian's libegl-dev libgl-dev (headers and the
# glvnd libraries) and, at run time, libegl-mesa0 libgl1-mesa-dri (Mesa's llvmpipe).
# GL functions are linked from glvnd's libOpenGL directly (OpenGL::OpenGL), no loader library.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

add_executable(gl_peer gl_peer.cc)
target_link_libraries(gl_peer PRIVATE gloam_scene gloam_io OpenGL::OpenGL OpenGL::EGL gloam_warnings)
# Beside gloam_bench_frame's folder layout: <build>/perf/peer/gl_peer, what compare.py expects.
set_target_properties(gl_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
