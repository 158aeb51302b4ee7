# Robot model and rigid-body dynamics (no DDS).
add_library(toehold_model INTERFACE)
target_link_libraries(toehold_model INTERFACE Eigen3::Eigen urdfdom::urdfdom_model)
