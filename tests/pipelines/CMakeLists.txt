hullcap_add_test(test_pipelines SOURCES pipelines_test.cpp
                 LIBS hullcap_pipeline_offline hullcap_pipeline_live hullcap_studio hullcap_motion
                 LABELS integration)
