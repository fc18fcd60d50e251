// Flat invocation index for 1-D problems dispatched as a 2-D grid: one dispatch dimension holds at most
// 65535 workgroups, so the host spreads the groups over x and y (see src/ops/flat_grid.h).
// Include it after `layout(local_size_x_id = 0) in;`: before that declaration glslang folds
// gl_WorkGroupSize to its default (1, 1, 1) and the index silently ignores the real workgroup size.
#ifndef ESAM_FLAT_GRID_GLSL
#define ESAM_FLAT_GRID_GLSL

uint esam_flat_group() { return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x; }

uint esam_flat_invocation() { return esam_flat_group() * gl_WorkGroupSize.x + gl_LocalInvocationID.x; }

#endif
