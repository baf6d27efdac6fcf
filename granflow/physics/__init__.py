"""Physics blocks. Each block (flow, temperature, interface, segregation) declares its fields and
contributes residual terms and boundary conditions; `model.build_model` joins the active ones into
one mixed space and one residual."""
