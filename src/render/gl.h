// The one place that includes OpenGL. Mesa's libGL exports every core 3.3 entry point, so prototypes
// are enough on Linux and no loader library is needed.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
