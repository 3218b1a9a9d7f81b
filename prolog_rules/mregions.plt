:- begin_tests(mregions, [setup(load_fixture(classes, mr)), cleanup(unload_scene(mr))]).

close_to(Expected, Actual) :-
    maplist([[EX, EY], [AX, AY]]>>(abs(EX-AX) < 1.0e-9, abs(EY-AY) < 1.0e-9), Expected, Actual).

mregions_of(Body, Poses, MRegions) :-
    footprints(mr, state(robot(0.5, 0.5, 0.0), Poses), Footprints),
    body_mregions(mr, Footprints, Body, MRegions).

status(Body, Poses, Direction, Active, Reason, By) :-
    mregions_of(Body, Poses, MRegions),
    memberchk(mregion(Direction, _, Active, Reason, By), MRegions).

test(directions, [true(Ds == ['+x', '-x', '+y', '-y'])]) :-
    findall(D, push_direction(D), Ds).

test(polygon_beside_the_opposite_face) :-
    mregion_polygon(pose(0.0, 0.0, 0.0), size(1.0, 0.5), 0.2, '+x', Corners, Face),
    Face == '-x',
    close_to([[-0.9, -0.25], [-0.5, -0.25], [-0.5, 0.25], [-0.9, 0.25]], Corners).

test(polygon_for_minus_y) :-
    mregion_polygon(pose(1.0, 2.0, 0.0), size(1.0, 0.5), 0.2, '-y', Corners, '+y'),
    close_to([[0.5, 2.25], [1.5, 2.25], [1.5, 2.65], [0.5, 2.65]], Corners).

test(polygon_turns_with_the_body) :-
    % a quarter turn maps the body's -x face to the world's -y side
    Yaw is pi / 2,
    mregion_polygon(pose(0.0, 0.0, Yaw), size(1.0, 0.5), 0.2, '+x', Corners, '-x'),
    close_to([[0.25, -0.9], [0.25, -0.5], [-0.25, -0.5], [-0.25, -0.9]], Corners).

test(all_active_in_open_floor) :-
    mregions_of('free-box', [], MRegions),
    forall(member(M, MRegions), M = mregion(_, _, true, none, none)).

test(occupied_by_a_wall) :-
    status('wall-box', [], '+x', false, occupied, wall).

test(axis_not_allowed) :-
    status(cart, [], '+y', false, 'axis-not-allowed', none),
    status(cart, [], '-y', false, 'axis-not-allowed', none),
    status(cart, [], '+x', true, none, none).

test(outside_workspace) :-
    status('edge-box', [], '-x', false, 'outside-workspace', none).

test(occupied_by_a_movable_body_of_the_state) :-
    status('free-box', [pose(cart, 4.5, 2.6, 0.0)], '-y', false, occupied, cart),
    status('free-box', [pose(cart, 4.5, 2.6, 0.0)], '+y', true, none, none).

test(axis_reason_before_the_others) :-
    % the cart's -y mRegion, pushed out of the workspace, is still reported as not allowed
    status(cart, [pose(cart, 4.5, 3.9, 0.0)], '-y', false, 'axis-not-allowed', none).

test(footprints_in_body_order_and_state_poses,
     [true(Bodies-Pose == [cart, 'edge-box', 'free-box', 'heavy-box', wall, 'wall-box']-pose(4.0, 1.0, 0.5))]) :-
    footprints(mr, state(robot(0.5, 0.5, 0.0), [pose(cart, 4.0, 1.0, 0.5)]), Footprints),
    findall(B, member(fp(B, _, _, _), Footprints), Bodies),
    memberchk(fp(cart, Pose, _, _), Footprints).

test(fixed_footprints_follow_a_reload, [setup(load_fixture(classes, mr_r)), cleanup(unload_scene(mr_r)),
                                        true(Bodies == [crate])]) :-
    footprints(mr_r, state(robot(0.5, 0.5, 0.0), []), [_|_]),
    load_fixture(regions, mr_r),
    footprints(mr_r, state(robot(0.5, 0.5, 0.0), []), Footprints),
    findall(B, member(fp(B, _, _, _), Footprints), Bodies).

test(fixed_bodies_stay_where_the_scene_put_them) :-
    status('wall-box', [pose(wall, 0.5, 0.5, 0.0)], '+x', false, occupied, wall).

test(a_view_gives_what_the_list_gives) :-
    % the scene's footprints with the state's laid over them, against all of the state's
    forall(member(Poses, [[], [pose(cart, 4.5, 2.6, 0.0)], [pose('free-box', 2.3, 2.5, 0.3),
                                                             pose('free-box', 9.0, 9.0, 0.0),
                                                             pose(wall, 0.5, 0.5, 0.0)],
                          [pose('wall-box', 2.3, 2.0, 0.0)]]),
           ( State = state(robot(0.5, 0.5, 0.0), Poses),
             footprints(mr, State, Listed),
             state_view(mr, State, View),
             forall(member(fp(B, _, _, BBox), Listed),
                    ( body_footprint(View, B, Fp), memberchk(Fp, Listed),
                      near_footprints(View, B, BBox, Near1), near_footprints(Listed, B, BBox, Near2),
                      Near1 == Near2,
                      (   body(mr, B, movable)
                      ->  body_mregions(mr, View, B, M1), body_mregions(mr, Listed, B, M2), M1 == M2
                      ;   true
                      ) )) )).

:- end_tests(mregions).
