linenav_add_executable(NAME linenavctl INSTALL SOURCES main.cpp DEPS linenav::pipeline CLI11::CLI11)
