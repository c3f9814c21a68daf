# The EGL carver against gold. Skips (with EGL's reason) where no EGL context
# can be created; the test target is not built without EGL at all.
if(NOT TARGET hullcap_carving_egl)
  return()
endif()
hullcap_add_test(test_carving_egl SOURCES egl_carver_test.cpp
                 LIBS hullcap_carving hullcap_carving_egl opencv_imgproc LABELS carving egl)
