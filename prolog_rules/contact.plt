:- begin_tests(contact, [setup(load_fixture(classes, ct)), cleanup(unload_scene(ct))]).

%  faces(+Body, +Poses, -Faces): Body's contact faces in the state of Poses.
faces(Body, Poses, Faces) :-
    state_view(ct, state(robot(0.5, 0.5, 0.0), Poses), View),
    body_footprint(View, Body, Footprint),
    contact_faces(ct, Footprint, Faces).

allowed(Body, Poses, X, Y) :-
    state_view(ct, state(robot(X, Y, 0.0), Poses), View),
    body_footprint(View, Body, Footprint),
    contact_faces(ct, Footprint, Faces),
    contact_allowed(ct, Footprint, Faces, X, Y).

test(every_face_in_open_floor, [true(Faces == ['+x', '-x', '+y', '-y'])]) :-
    faces('free-box', [], Faces).

test(a_face_in_a_wall_is_none, [true(Faces == ['-x', '+y', '-y'])]) :-
    faces('wall-box', [], Faces).

test(a_face_the_body_forbids_is_none, [true(Faces == ['+x', '-x'])]) :-
    faces(cart, [], Faces).

test(a_face_with_room_before_the_workspace_edge_is_one, [true(Faces == ['+x', '-x', '+y', '-y'])]) :-
    % 0.1 m from the border: less than the robot, but room to wedge into (the paper: outside)
    faces('edge-box', [], Faces).

test(a_face_flush_against_the_workspace_edge_is_none, [true(Faces == ['+x', '+y', '-y'])]) :-
    faces('edge-box', [pose('edge-box', 5.8, 3.0, 0.0)], Faces).

test(a_face_a_little_off_a_wall_is_one, [true(Faces == ['+x', '-x', '+y', '-y'])]) :-
    % the wall box moved 2 cm off the wall's right face
    faces('wall-box', [pose('wall-box', 2.32, 2.0, 0.0)], Faces).

test(a_movable_occupant_leaves_the_face, [true(Faces == ['+x', '-x', '+y', '-y'])]) :-
    % the cart below the free box fills its +y push's mRegion (the paper's rule: inactive)
    faces('free-box', [pose(cart, 4.5, 1.6, 0.0)], Faces).

test(a_body_too_heavy_to_move_takes_the_face, [true(Faces == ['+x', '-x', '+y'])]) :-
    % the free box put right below the heavy box, which no push moves from where it is
    faces('free-box', [pose('free-box', 1.0, 2.6, 0.0)], Faces).

test(faces_follow_the_pose, [true(Faces == ['+x', '-x', '+y', '-y'])]) :-
    faces('wall-box', [pose('wall-box', 3.0, 2.0, 0.0)], Faces).

test(beside_a_face_and_at_a_corner) :-
    allowed('free-box', [], 4.05, 2.0),        % beside the -x face: a +x push
    allowed('free-box', [], 4.5, 2.55),        % beside the +y face
    allowed('free-box', [], 4.15, 2.35),       % the corner between them
    \+ allowed('free-box', [], 4.5, 1.35),     % beyond the mRegions' depth
    \+ allowed('free-box', [], 4.5, 2.0).      % inside the box

test(a_corner_beside_a_face_not_allowed) :-
    \+ allowed('wall-box', [], 2.05, 2.35),    % beside the +x push's face, in the wall
    allowed('wall-box', [], 2.55, 2.35),       % the other corner on top
    \+ allowed(cart, [], 4.95, 1.15),          % beside the cart's -x push and its +y face
    allowed(cart, [], 5.05, 0.8).              % beside its -x push's face

test(a_turned_body_is_touched_in_its_own_frame) :-
    % the free box turned a quarter: its +y face looks along the world's -x
    Yaw is pi / 2,
    allowed('free-box', [pose('free-box', 4.5, 2.0, Yaw)], 4.05, 2.0),
    \+ allowed('free-box', [pose('free-box', 4.5, 2.0, Yaw)], 4.5, 2.0).

:- end_tests(contact).
