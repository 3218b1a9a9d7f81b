:- begin_tests(rectangles).

about(Expected, Actual) :- abs(Expected - Actual) < 1.0e-9.

test(touching_is_not_overlapping) :-
    \+ rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[1, 0], [2, 0], [2, 1], [1, 1]]).

test(tolerance_is_touching) :-
    % half the tolerance (eps/1, 10^-6 m) deep is touching, twice it is overlapping, also for
    % a turned rectangle (the separating axes)
    \+ rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[0.9999995, 0], [2, 0], [2, 1], [0.9999995, 1]]),
    rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[0.999998, 0], [2, 0], [2, 1], [0.999998, 1]]),
    Diamond = [[1, 0], [2, -1], [3, 0], [2, 1]],
    \+ rectangles_overlap([[-1, -1], [1.0000005, -1], [1.0000005, 1], [-1, 1]], Diamond),
    rectangles_overlap([[-1, -1], [1.000002, -1], [1.000002, 1], [-1, 1]], Diamond).

test(overlap) :-
    rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[0.9, 0.9], [2, 0.9], [2, 2], [0.9, 2]]).

test(separating_axis_of_a_turned_rectangle) :-
    % a diamond whose bounding box overlaps the unit square's corner region but which does not
    D = [[1.6, 0.8], [2.4, 1.6], [1.6, 2.4], [0.8, 1.6]],
    \+ rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], D),
    rectangles_overlap([[0, 0], [1.3, 0], [1.3, 1.3], [0, 1.3]], D).

test(point_in_rectangle) :-
    R = [[0, 0], [2, 0], [2, 1], [0, 1]],
    point_in_rectangle(1, 0.5, R),
    point_in_rectangle(2, 1, R),
    \+ point_in_rectangle(2.1, 0.5, R).


test(slop_is_touching, [nondet]) :-
    % 4 mm deep is still touching at a slop of 5 mm, 6 mm is overlapping
    contact_slop(Slop),
    abs(Slop - 0.005) < 1.0e-12,
    \+ rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[0.996, 0], [2, 0], [2, 1], [0.996, 1]], Slop),
    rectangles_overlap([[0, 0], [1, 0], [1, 1], [0, 1]], [[0.994, 0], [2, 0], [2, 1], [0.994, 1]], Slop).

test(frame_axes_of_a_quarter_turn) :-
    Yaw is pi / 2,
    pose_frame(pose(0.0, 0.0, Yaw), Frame),
    frame_axis(Frame, '+x', [X1, Y1]), about(0.0, X1), about(1.0, Y1),
    frame_axis(Frame, '-y', [X2, Y2]), about(1.0, X2), about(0.0, Y2).

test(first_contact_head_on) :-
    first_contact([[0, 0], [1, 0], [1, 1], [0, 1]], [1.0, 0.0], [[3, 0.5], [4, 0.5], [4, 2], [3, 2]],
                  0.005, D),
    about(2.0, D).

test(first_contact_needs_more_than_the_slop) :-
    % moving along x, 4 mm of overlap in y: the obstacle is slid past, never entered
    \+ first_contact([[0, 0], [1, 0], [1, 1], [0, 1]], [1.0, 0.0],
                     [[3, 0.996], [4, 0.996], [4, 2], [3, 2]], 0.005, _),
    first_contact([[0, 0], [1, 0], [1, 1], [0, 1]], [1.0, 0.0],
                  [[3, 0.994], [4, 0.994], [4, 2], [3, 2]], 0.005, _).

test(no_contact_behind) :-
    \+ first_contact([[0, 0], [1, 0], [1, 1], [0, 1]], [1.0, 0.0], [[-3, 0], [-2, 0], [-2, 1], [-3, 1]],
                     0.005, _).

test(exit_distance_to_the_nearest_side) :-
    exit_distance([[1, 1], [2, 1], [2, 2], [1, 2]], [0.0, -1.0], bbox(0, 0, 10, 10), D1),
    about(1.0, D1),
    exit_distance([[1, 1], [2, 1], [2, 2], [1, 2]], [0.6, 0.8], bbox(0, 0, 10, 10), D2),
    about(8.0 / 0.8, D2).

:- end_tests(rectangles).
