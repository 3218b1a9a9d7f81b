:- begin_tests(classification, [setup(load_fixture(classes, cl)), cleanup(unload_scene(cl))]).

%  The scene's initial state, or one with the given poses.
footprints_with(Poses, Footprints) :-
    footprints(cl, state(robot(0.5, 0.5, 0.0), Poses), Footprints).

class_of(Body, Poses, Class, Knowledge) :-
    footprints_with(Poses, Footprints),
    classify(cl, Footprints, Body, Class, Knowledge).

test(kinds, [true(Kinds == [cart-movable, 'edge-box'-movable, 'free-box'-movable,
                            'heavy-box'-immovable, wall-fixed, 'wall-box'-movable])]) :-
    findall(B-K, body_kind(cl, B, K), Kinds).

test(kind_of_an_unknown_body, [fail]) :-
    body_kind(cl, nobody, _).

test(friction_force, [true(abs(F - 49.05) < 1.0e-9)]) :-
    friction_force(cl, 'heavy-box', F).

test(fixed_body) :-
    class_of(wall, [], 'FixedBody', knowledge(fixed, [], [], [])).

test(too_heavy_is_fixed_for_this_robot) :-
    class_of('heavy-box', [], 'FixedBody', knowledge(immovable, [], [], [])).

test(free_in_open_floor) :-
    class_of('free-box', [], 'FreelyMovableBody', knowledge(movable, ['+x', '-x', '+y', '-y'], MRs, Pushes)),
    length(MRs, 4), length(Pushes, 4).

test(against_a_wall) :-
    class_of('wall-box', [], 'ConstraintOrientedMovableBody', knowledge(movable, ['-x', '+y', '-y'], _, _)).

test(freed_when_pushed_off_the_wall) :-
    class_of('wall-box', [pose('wall-box', 3.0, 2.0, 0.0)], 'FreelyMovableBody', _).

test(car_like_body_always_constraint_oriented) :-
    class_of(cart, [], 'ConstraintOrientedMovableBody', knowledge(movable, ['+x', '-x'], _, _)).

test(near_the_border) :-
    class_of('edge-box', [], 'ConstraintOrientedMovableBody', knowledge(movable, ['+x', '+y', '-y'], _, _)).

test(rotated_quarter_turn_against_the_wall) :-
    % turned by 90 degrees, the body's +y face now touches the wall: -y pushes are lost
    Yaw is pi / 2,
    class_of('wall-box', [pose('wall-box', 2.3, 2.0, Yaw)], 'ConstraintOrientedMovableBody',
             knowledge(movable, ['+x', '-x', '+y'], _, _)).

%  The memo of push travels stays within its limit however many poses are asked about, and
%  answers after it was emptied as before.
test(travel_memo_bounded) :-
    class_of('free-box', [], _, First),
    classification:travel_memo_spare(Spare),
    classification:memo_limit(cl, Spare, Limit),
    Poses is Limit + 10,
    forall(between(1, Poses, I),
           ( X is 2.0 + I / (10 * Poses),
             class_of('free-box', [pose('free-box', X, 2.0, 0.0)], _, _) )),
    predicate_property(classification:travel_memo_(_, _, _, _, _), number_of_clauses(Kept)),
    assertion(Kept =< Limit),
    class_of('free-box', [], _, Again),
    assertion(Again == First).

%  One memo for the process: the travels found in one thread are there for the others (a
%  memo per thread grew with the number of a service's threads).
test(travel_memo_shared_by_threads) :-
    Pose = pose('free-box', 2.25, 2.0, 0.0),
    thread_create(class_of('free-box', [Pose], _, _), Id),
    thread_join(Id, true),
    once(classification:travel_memo_(_, cl, _, 'free-box'-pose(2.25, 2.0, 0.0), _)).

:- end_tests(classification).

%  Its own unit: a scene loaded and unloaded beside cl leaves erased clauses in scene_kb's facts,
%  on which the tests above would report choicepoints.
:- begin_tests(classification_reload, [setup(load_fixture(classes, cl_r)), cleanup(unload_scene(cl_r))]).

test(kinds_follow_a_reload, [true(Kinds == [crate-immovable])]) :-
    body_kind(cl_r, wall, fixed),
    load_fixture(regions, cl_r),
    findall(B-K, body_kind(cl_r, B, K), Kinds).

:- end_tests(classification_reload).
