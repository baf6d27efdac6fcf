// An eccentric quasi-2D hopper (granflow example, cases/eccentric_hopper.yaml): a bin 120 mm wide with an
// off-centre 15 mm slot at the bottom, a 45-degree wall on the right and a rounded (40 mm radius) corner
// down to the slot on the left. Planar section in z = 0, metres, y up. Point sizes are ignored: the case's
// scene.mesh sets the element sizes. Physical curves name the boundaries granflow knows.
Point(1) = {0.0, 0.0, 0};          // left end of the slot
Point(2) = {0.015, 0.0, 0};        // right end of the slot
Point(3) = {0.08, 0.065, 0};       // top of the 45-degree wall
Point(4) = {0.08, 0.25, 0};
Point(5) = {-0.04, 0.25, 0};
Point(6) = {-0.04, 0.04, 0};       // start of the rounded corner
Point(7) = {0.0, 0.04, 0};         // its centre
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 6};
Circle(6) = {6, 7, 1};
Curve Loop(1) = {1, 2, 3, 4, 5, 6};
Plane Surface(1) = {1};
Physical Curve("outlet") = {1};
Physical Curve("wall") = {2, 3, 5, 6};
Physical Curve("top") = {4};
