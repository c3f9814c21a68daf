# Headless EGL context and GL object tests. Each test skips (GTEST_SKIP, with
# the reason) where no EGL driver can give a context.
if(NOT TARGET hullcap_gl)
  return()
endif()
hullcap_add_test(test_gl SOURCES egl_context_test.cpp LIBS hullcap_gl LABELS gl egl)
