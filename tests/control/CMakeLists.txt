magmas_add_test(test_control_riccati SOURCES test_riccati.cpp LIBS magmas::core)
magmas_add_test(test_control_numerics SOURCES test_control_numerics.cpp LIBS magmas::core)
magmas_add_test(test_control_slicot SOURCES test_slicot.cpp LIBS magmas::core)
magmas_add_test(test_control_controllability SOURCES test_controllability.cpp test_controllability_battery.cpp LIBS magmas::core)
magmas_add_test(test_control_magmas_controllers SOURCES test_magmas_controllers.cpp test_redundant_workspace_control.cpp
                LIBS magmas::core)
magmas_add_test(test_control_inverse_kinematics SOURCES test_inverse_kinematics.cpp LIBS magmas::core)
