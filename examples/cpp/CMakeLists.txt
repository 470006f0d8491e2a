# A small user project on an installed nefem:
#   cmake --install build --prefix PREFIX          (in the nefem source tree)
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-example
#   build-example/integrate_one part.nefem.h5
cmake_minimum_required(VERSION 3.25)
project(nefem_integrate_one LANGUAGES CXX)

# nefem's headers are C++20.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(nefem REQUIRED)

add_executable(integrate_one integrate_one.cpp)
target_link_libraries(integrate_one PRIVATE nefem::nefem)
