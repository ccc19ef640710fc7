# The layer graph of docs/architecture.md, checked against every #include of the sources.
magmas_add_test(test_layers SOURCES test_layers.cpp layer_check.cpp LIBS)
