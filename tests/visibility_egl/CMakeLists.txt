# EGL visibility against the CPU item buffer. Skips (with EGL's reason) where
# no EGL context can be created; not built without EGL at all.
if(NOT TARGET hullcap_visibility_egl OR NOT TARGET hullcap_carving)
  return()
endif()
hullcap_add_test(test_visibility_egl SOURCES egl_visibility_test.cpp
                 LIBS hullcap_visibility hullcap_visibility_egl hullcap_carving LABELS visibility egl)
