// Force-included into Dear ImGui's OpenGL3 backend in the web build only (web.cmake).
// The backend reads about twenty pieces of GL state back before every frame's drawing, to
// restore them afterwards. In a browser each read is WebGL's getParameter or isEnabled, a
// synchronous round trip to the GPU process that waits for all the drawing before it:
// with Chromium's software renderer here, 100-300 ms per frame of the main thread. The
// studio owns its whole GL context and sets what it draws with every frame, so nothing
// needs restoring: the backend's state reads are answered with GL's defaults, without
// asking. Every other query goes to GL.
#pragma once

#include <GLES3/gl3.h>

namespace mrta_gl_state_web {

inline void GetIntegerv(GLenum pname, GLint* v) {
  switch (pname) {
    case GL_ACTIVE_TEXTURE: *v = GL_TEXTURE0; return;
    case GL_CURRENT_PROGRAM:
    case GL_TEXTURE_BINDING_2D:
    case GL_SAMPLER_BINDING:
    case GL_ARRAY_BUFFER_BINDING:
    case GL_VERTEX_ARRAY_BINDING: *v = 0; return;
    case GL_VIEWPORT:
    case GL_SCISSOR_BOX: v[0] = v[1] = v[2] = v[3] = 0; return;  // set again before drawing
    case GL_BLEND_SRC_RGB:
    case GL_BLEND_SRC_ALPHA: *v = GL_ONE; return;
    case GL_BLEND_DST_RGB:
    case GL_BLEND_DST_ALPHA: *v = GL_ZERO; return;
    case GL_BLEND_EQUATION_RGB:
    case GL_BLEND_EQUATION_ALPHA: *v = GL_FUNC_ADD; return;
    default: glGetIntegerv(pname, v);
  }
}

inline GLboolean IsEnabled(GLenum) { return GL_FALSE; }  // blend, cull, depth, stencil, scissor

}  // namespace mrta_gl_state_web

#define glGetIntegerv mrta_gl_state_web::GetIntegerv
#define glIsEnabled mrta_gl_state_web::IsEnabled
