:- begin_tests(push_effects, [setup(load_fixture(pushes, pe)), cleanup(unload_scene(pe))]).

%  push(+Body, +Poses, +Direction, -Travel, -StoppedBy, -Useful): the effect of pushing Body
%  along Direction in the state of Poses (the other bodies where the scene put them).
push(Body, Poses, Direction, Travel, StoppedBy, Useful) :-
    push(Body, Poses, Direction, Travel, StoppedBy, Useful, _, _).

%  push(..., -Chain, -Force): and the bodies it carries along, with their friction and its own.
push(Body, Poses, Direction, Travel, StoppedBy, Useful, Chain, Force) :-
    kappa(pe, state(robot(5.0, 1.0, 0.0), Poses), Bodies),
    memberchk(body(Body, _, _, _, MRegions), Bodies),
    memberchk(mregion(Direction, _, _, _, push(Travel, StoppedBy, Useful, Chain, Force), _), MRegions).

about(Expected, Actual) :- abs(Expected - Actual) < 1.0e-9.

test(kinds, [true(Kinds == [wall-fixed, flush-movable, heavy-immovable, 'post-left'-fixed,
                            'post-right'-fixed, pocketed-jammed, turned-movable, crate-movable])]) :-
    findall(B-K, body_kind(pe, B, K), Kinds).

test(stopped_by_a_body_too_heavy_to_push) :-
    push(flush, [], '+x', T, body(heavy), true),         % 6.8 - 5.5
    about(1.3, T).

test(a_movable_body_is_pushed_along) :-
    % flush meets crate after 1.3 m; the two (4.9 N each) are within the robot's 10 N, and crate
    % reaches the workspace edge 2.8 m later
    push(flush, [], '-x', T, workspace_edge, true, Chain, F),
    about(4.1, T),
    Chain == [crate],
    about(2 * 0.5 * 1.0 * 9.81, F).

test(a_chain_stops_where_it_needs_more_than_the_robot_can_push) :-
    % turned, put 0.6 m left of crate, would make three boxes of 4.9 N each: 14.7 N > 10 N
    push(flush, [pose(turned, 2.0, 2.8, 0.0)], '-x', T, body(turned), true, Chain, F),
    about(1.9, T),
    Chain == [crate],
    about(2 * 0.5 * 1.0 * 9.81, F).

test(a_chain_too_heavy_from_the_start_is_no_push) :-
    % crate put against flush's left face and turned against crate's: pushing turned +x means
    % pushing all three at once
    push(turned, [pose(crate, 4.3, 2.8, 0.0), pose(turned, 3.9, 2.8, 0.0)], '+x', T, body(flush), false, [crate], _),
    about(0.0, T).

test(a_push_carries_along_what_it_meets_to_where_that_stops) :-
    % crate meets flush after 1.3 m, flush meets heavy 1.3 m later
    push(crate, [], '+x', T, body(heavy), true, Chain, _),
    about(2.6, T),
    Chain == [flush].

test(into_the_wall_it_rests_against_has_no_travel) :-
    push(flush, [], '+y', T, body(wall), false),
    about(0.0, T).

test(travel_without_an_mregion_is_not_useful) :-
    % flush could slide down 2.6 m, but the robot cannot stand above it, in the wall
    push(flush, [], '-y', T, workspace_edge, false),
    about(2.6, T).

test(sliding_along_a_wall_it_touches) :-
    push(crate, [pose(flush, 5.0, 1.0, 0.0)], '+x', T, body(heavy), true),   % along the wall's face, to heavy
    about(3.6, T).

test(a_little_inside_a_wall_still_slides_along_it) :-
    % 3 mm into the wall, as the physics leaves a box pushed along it: no contact before the edge
    push(flush, [pose(flush, 5.0, 2.803, 0.0), pose(crate, 3.0, 1.0, 0.0)], '-x', T, workspace_edge, true),
    about(4.5, T),
    push(flush, [pose(flush, 5.0, 2.803, 0.0)], '+y', 0.0, body(wall), false).

test(a_turned_box_leaves_the_workspace_diagonally) :-
    % its top corner, 0.2 sqrt 2 above its centre, meets y = 6 after (6 - 5 - 0.2 sqrt 2) sqrt 2
    push(turned, [], '+x', T, workspace_edge, true),
    about((1.0 - 0.2 * sqrt(2)) * sqrt(2), T).

test(a_turned_box_meets_a_wall_with_its_corner) :-
    % moving by (t, -t), its bottom corner (2, 5 - 0.2 sqrt 2) meets the wall's top face y = 3.2
    push(turned, [], '-y', T, body(wall), true),
    about((5.0 - 0.2 * sqrt(2) - 3.2) * sqrt(2), T).

test(pushes_follow_the_state) :-
    push(flush, [pose(flush, 5.0, 1.0, 0.0)], '+x', T, workspace_edge, true),   % below heavy
    about(4.5, T).

test(jammed_is_fixed_for_this_robot) :-
    kappa(pe, state(robot(5.0, 1.0, 0.0), []), Bodies),
    memberchk(body(pocketed, 'FixedBody', jammed, [], []), Bodies),
    validity(pe, state(robot(1.0, 0.65, 0.0), []), [pocketed],
             validity(false, [violation(pocketed, 'fixed-body', Detail)])),
    once(sub_string(Detail, _, _, _, "jammed")).

test(the_least_useful_travel_is_one_centimetre) :-
    % the contract: a push is useful when its mRegion is active and it travels at least 1 cm
    useful_push(true, 0.01, true),
    useful_push(true, 0.0099, false).

test(useful_from_the_least_travel) :-
    min_travel(Min),
    Below is Min - 1.0e-9,
    useful_push(true, Min, true),
    useful_push(true, Below, false),
    useful_push(false, 5.0, false).

test(travel_against_an_axis_aligned_obstacle) :-
    Box = fp(b, pose(0.5, 0.5, 0.0), [[0, 0], [1, 0], [1, 1], [0, 1]], bbox(0, 0, 1, 1)),
    Obstacle = fp(o, pose(3.5, 0.5, 0.0), [[3, 0], [4, 0], [4, 1], [3, 1]], bbox(3, 0, 4, 1)),
    obstacle_index([Obstacle], bbox(0, 0, 10, 10), Index),
    push_travel(Box, '+x', Index, bbox(0, 0, 10, 10), T1, body(o)),
    about(2.0, T1),
    push_travel(Box, '+y', Index, bbox(0, 0, 10, 10), T2, workspace_edge),
    about(9.0, T2),
    push_travel(Box, '-x', Index, bbox(0, 0, 10, 10), T3, workspace_edge),
    about(0.0, T3).

test(the_index_finds_every_obstacle_in_a_sweep, [true(Found == [fp(c, p, [], bbox(8.5, 0.5, 9.5, 1.5)),
                                                               fp(a, p, [], bbox(0.1, 0.1, 0.2, 9.9))])]) :-
    % a long wall meeting many cells is listed once; an obstacle outside the box is not found
    Obstacles = [fp(c, p, [], bbox(8.5, 0.5, 9.5, 1.5)), fp(a, p, [], bbox(0.1, 0.1, 0.2, 9.9)),
                 fp(d, p, [], bbox(5, 8, 6, 9)), fp(e, p, [], bbox(0.5, 5, 0.6, 5.1))],
    obstacle_index(Obstacles, bbox(0, 0, 10, 10), Index),
    indexed_obstacles(Index, bbox(0.0, 0.5, 9.0, 1.0), Found).

:- end_tests(push_effects).
