add_executable(optivol main.cpp)
target_link_libraries(optivol PRIVATE optivol_core CLI11::CLI11)
