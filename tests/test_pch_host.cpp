// Host of the tests' shared precompiled header (tests/CMakeLists.txt, magmas_test_pch): the
// header is compiled with this target's flags, which every test shares. Not a test itself:
// gtest_main runs no test and exits 0.
