:- begin_tests(inference, [setup(load_fixture(classes, in)), cleanup(unload_scene(in))]).

state(Robot, Poses, state(Robot, Poses)).

test(kappa_lists_every_body_in_order,
     [true(Classes == [cart-'ConstraintOrientedMovableBody', 'edge-box'-'ConstraintOrientedMovableBody',
                       'free-box'-'FreelyMovableBody', 'heavy-box'-'FixedBody', wall-'FixedBody',
                       'wall-box'-'ConstraintOrientedMovableBody'])]) :-
    initial_state(in, State),
    kappa(in, State, Bodies),
    findall(B-C, member(body(B, C, _, _, _), Bodies), Classes).

test(state_dependent_and_static_parts,
     [true(Parts == [cart, 'edge-box', 'free-box', 'wall-box']-['heavy-box', wall])]) :-
    initial_state(in, State),
    inference(in, State, none, kappa(Movable, none)),
    static_kappa(in, Static),
    findall(B, member(body(B, _, _, _, _), Movable), Pushable),
    findall(B, member(body(B, _, _, _, _), Static), Fixed),
    Parts = Pushable-Fixed.

test(mregions_answered_with_flat_corners) :-
    initial_state(in, State),
    kappa(in, State, Bodies),
    memberchk(body('wall-box', _, movable, _, MRegions), Bodies),
    MRegions = [mregion('+x', occupied, wall, [X0, Y0|_], _, false), mregion('-x', none, none, Corners, _, true)|_],
    abs(X0 - 1.7) < 1.0e-9, abs(Y0 - 1.8) < 1.0e-9,
    length(Corners, 8).

test(no_previous_no_changes) :-
    initial_state(in, State),
    inference(in, State, none, kappa(_, none)).

test(changes_when_pushed_off_the_wall,
     [true(Changes == [change('wall-box', 'ConstraintOrientedMovableBody', 'FreelyMovableBody',
                              ['+x'], [])])]) :-
    initial_state(in, Before),
    state(robot(2.9, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0)], After),
    inference(in, After, Before, kappa(_, Changes)).

test(changes_when_a_body_comes_close,
     [true(Changes == [change(cart, 'ConstraintOrientedMovableBody', 'ConstraintOrientedMovableBody',
                              [], ['+x']),
                       change('free-box', 'FreelyMovableBody', 'ConstraintOrientedMovableBody',
                              [], ['-x'])])]) :-
    % the cart, pushed up beside the free box, fills the mRegion beside the box's +x face, and
    % the box fills the one beside the cart's -x face
    initial_state(in, Before),
    state(robot(4.5, 0.3, 0.0), [pose(cart, 5.2, 2.3, 0.0)], After),
    inference(in, After, Before, kappa(_, Changes)).

test(unchanged_state_no_changes) :-
    initial_state(in, State),
    inference(in, State, State, kappa(_, [])).

test(push_from_an_active_mregion) :-
    % robot touching the free box's -x face, centred on it: in the +x mRegion
    state(robot(4.1, 2.0, 0.0), [], S),
    validity(in, S, ['free-box'], validity(true, [])).

test(push_from_a_corner_between_two_contact_faces) :-
    % beyond the free box's -x and +y faces, both faces it may be touched from: corner first
    state(robot(4.15, 2.35, 0.0), [], S),
    validity(in, S, ['free-box'], validity(true, [])).

test(push_from_a_corner_beside_a_face_in_a_wall_refused) :-
    % beyond the wall box's +x face (its +x push's mRegion lies in the wall) and its +y face
    state(robot(2.05, 2.35, 0.0), [], S),
    validity(in, S, ['wall-box'], validity(false, [violation('wall-box', 'not-in-active-mregion', _)])).

test(push_from_an_mregion_a_movable_body_occupies) :-
    % the cart, moved below the free box, fills its +y push's mRegion: the paper's rule would
    % refuse the contact, this one allows it (the robot pushes the cart along, or wedges)
    state(robot(4.5, 1.65, 0.0), [pose(cart, 4.5, 1.6, 0.0)], S),
    kappa(in, S, Bodies),
    memberchk(body('free-box', _, _, _, MRegions), Bodies),
    memberchk(mregion('+y', occupied, cart, _, _, true), MRegions),
    validity(in, S, ['free-box'], validity(true, [])).

test(push_from_too_far_refused) :-
    % more than the mRegions' depth (0.4 m) below the free box's -y face
    state(robot(4.5, 1.35, 0.0), [], S),
    validity(in, S, ['free-box'], validity(false, [violation('free-box', 'not-in-active-mregion', _)])).

test(validity_reads_only_the_touched_bodies_poses) :-
    % other movable bodies elsewhere change nothing about the contact with the free box
    state(robot(4.15, 2.35, 0.0), [], Alone),
    state(robot(4.15, 2.35, 0.0), [pose(cart, 4.5, 2.6, 0.0), pose('edge-box', 3.5, 2.0, 0.0)], Crowded),
    validity(in, Alone, ['free-box'], V),
    validity(in, Crowded, ['free-box'], V).

test(push_from_a_side_not_allowed_refused) :-
    % beside the cart's +y face, in its -y mRegion, which its push axes do not allow, and at its
    % corner beside that face and its -x face
    state(robot(4.5, 1.2, 0.0), [], S),
    validity(in, S, [cart], validity(false, [violation(cart, 'not-in-active-mregion', _)])),
    state(robot(4.95, 1.15, 0.0), [], Corner),
    validity(in, Corner, [cart], validity(false, [violation(cart, 'not-in-active-mregion', _)])),
    state(robot(5.0, 0.8, 0.0), [], Beside),
    validity(in, Beside, [cart], validity(true, [])).

test(focus_answers_for_the_bodies_named,
     [true(Names == [cart, 'free-box'])]) :-
    initial_state(in, State),
    inference(in, State, none, ['free-box', cart, wall], kappa(Focused, none)),
    findall(B, member(body(B, _, _, _, _), Focused), Names),
    inference(in, State, none, kappa(All, none)),
    forall(member(Body, Focused), memberchk(Body, All)).

test(fixed_and_immovable_contacts,
     [true(Reasons == ['heavy-box'-'fixed-body', wall-'fixed-body'])]) :-
    state(robot(1.0, 2.0, 0.0), [], S),
    validity(in, S, [wall, 'heavy-box'], validity(false, Violations)),
    findall(B-R, member(violation(B, R, _), Violations), Reasons),
    memberchk(violation('heavy-box', _, Detail), Violations),
    once(sub_string(Detail, _, _, _, "immovable")).

test(unknown_body) :-
    state(robot(1.0, 1.0, 0.0), [], S),
    validity(in, S, [ghost], validity(false, [violation(ghost, 'unknown-body', _)])).

test(outside_workspace) :-
    state(robot(-0.5, 1.0, 0.0), [], S),
    validity(in, S, [], validity(false, [violation(none, 'outside-workspace', _)])).

test(no_contacts_inside_is_valid) :-
    state(robot(1.0, 1.0, 0.0), [], S),
    validity(in, S, [], validity(true, [])).

test(validities_answer_each_check_as_validity) :-
    state(robot(4.1, 2.0, 0.0), [], Inside),
    state(robot(4.5, 1.35, 0.0), [], Far),
    Checks = [check(Inside, ['free-box']), check(Far, ['free-box']), check(Inside, [])],
    validities(in, Checks, Batch),
    findall(V, ( member(check(S, C), Checks), validity(in, S, C, V) ), One),
    Batch == One,
    Batch = [validity(true, _), validity(false, _), validity(true, [])].

test(validities_whose_body_poses_change_within_the_batch) :-
    % the knowledge kept between checks of the same body poses must not leak into the next
    % poses: pushed off the wall, the wall box's +x mRegion is active and allows the contact
    state(robot(2.9, 2.0, 0.0), [], AgainstWall),
    state(robot(2.65, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0)], OffWall),
    state(robot(1.0, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0)], AtWall),
    Checks = [check(AgainstWall, ['wall-box']), check(AgainstWall, ['wall-box', wall]),
              check(OffWall, ['wall-box']), check(AtWall, [wall, ghost]),
              check(AgainstWall, ['wall-box'])],
    validities(in, Checks, Batch),
    findall(V, ( member(check(S, C), Checks), validity(in, S, C, V) ), One),
    Batch == One,
    Batch = [_, _, validity(Valid, _)|_],
    Valid == true.

test(evaluate_simplifies_away_a_nonvalid_disjunct,
     [true(Psi-Props == eventually(prop(p2))-[p1])]) :-
    set_region_access(in, [access(p1, true, false, false, false, false),
                           access(p2, true, true, true, true, true)]),
    evaluate(in, or(eventually(prop(p1)), eventually(prop(p2))), evaluation(Psi, Nonvalid, Bodies)),
    findall(P, member(nonvalid(P, _, _), Nonvalid), Props),
    length(Bodies, 6).

test(evaluate_infeasible) :-
    set_region_access(in, [access(p1, true, false, false, false, false)]),
    evaluate(in, and(eventually(prop(p1)), eventually(prop(p2))), evaluation(null, _, _)).

test(evaluate_without_formula) :-
    set_region_access(in, []),
    evaluate(in, none, evaluation(none, [], _)).

%  The knowledge memo: states in which the cart comes into free-box's -y mRegion and into the way
%  of its pushes, and leaves again, asked in turn, twice over.
memo_states([[], [pose(cart, 4.5, 1.6, 0.0)], [], [pose(cart, 4.5, 1.6, 0.0)],
             [pose(cart, 5.2, 2.0, 0.0)], [pose('free-box', 3.0, 2.0, 0.0)], [pose(cart, 4.5, 1.6, 0.0)], []]).

test(knowledge_memo_answers_what_the_rules_find, [setup(retractall(inference:knowledge_memo_(_, _, _, _, _, _)))]) :-
    memo_states(States),
    forall(member(Poses, States),
           ( state_view(in, state(robot(0.5, 0.5, 0.0), Poses), View),
             forall(body_kind(in, B, movable),
                    ( inference:body_knowledge(in, View, B, Memo),
                      inference:found_knowledge(in, View, B, Found),
                      assertion(Memo == Found) )) )).

test(knowledge_memo_keeps_a_neighbourhood_once,
     [setup(retractall(inference:knowledge_memo_(_, _, _, _, _, _))), true(Counts == [1, 1, 2, 2])]) :-
    memo_states([S0, S1, _, _, S2|_]),
    findall(N, ( member(Poses, [S0, S0, S1, S2]),
                 movable_kappa(in, state(robot(0.5, 0.5, 0.0), Poses), _),
                 aggregate_all(count, inference:knowledge_memo_(_, in, _, 'free-box'-_, _, _), N) ),
            Counts).

test(knowledge_memo_bounded, [setup(retractall(inference:knowledge_memo_(_, _, _, _, _, _)))]) :-
    inference:knowledge_memo_spare(Spare),
    classification:memo_limit(in, Spare, Limit),
    Poses is Limit + 10,
    forall(between(1, Poses, I),
           ( X is 4.4 + I / (10 * Poses),
             movable_kappa(in, state(robot(0.5, 0.5, 0.0), [pose('free-box', X, 2.0, 0.0)]), _) )),
    predicate_property(inference:knowledge_memo_(_, _, _, _, _, _), number_of_clauses(Kept)),
    assertion(Kept =< Limit).

:- end_tests(inference).
