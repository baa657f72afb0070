# Test and benchmark support. The Bullet mirror of an obstacle field is the
# reference the analytic geometry is cross-checked against; Bullet is linked
# here only, never into the production libraries.
add_library(coadm_bullet_mirror STATIC bullet_scene.cpp)
target_include_directories(coadm_bullet_mirror PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(coadm_bullet_mirror PUBLIC coadm_geometry PkgConfig::BULLET)
coadm_warnings(coadm_bullet_mirror)
