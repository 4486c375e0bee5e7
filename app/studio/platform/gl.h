// The OpenGL API the studio calls itself (the terrain texture in draw/map_view.cpp):
// desktop OpenGL 3.3 natively, OpenGL ES 3 (WebGL 2) under Emscripten. The calls used
// are common to both; only the header differs.
#pragma once

#if defined(__EMSCRIPTEN__)
#include <GLES3/gl3.h>
#else
#include <GL/gl.h>
#endif
