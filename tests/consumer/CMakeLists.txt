# A project outside the svdag tree that uses the installed package, as a user
# would: cmake -S tests/consumer -B <dir> -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.20)
project(svdag_consumer LANGUAGES C)

find_package(svdag 1.0 CONFIG REQUIRED)

add_executable(svdag_consumer main.c)
set_target_properties(svdag_consumer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(svdag_consumer PRIVATE -Wall -Wextra -Werror)
target_link_libraries(svdag_consumer PRIVATE svdag::svdag)
