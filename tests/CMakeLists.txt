include(GoogleTest)
add_subdirectory(optics)
add_subdirectory(scenes)
add_subdirectory(app)
