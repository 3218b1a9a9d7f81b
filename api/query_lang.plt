/*  plunit suite of api/query_lang.pl:  swipl -g "run_tests, halt" api/query_lang.plt

    Loads the rule base and, as the scene, the rule base's tiny `classes` fixture: a wall, the
    wall-box against it, the free-box, the heavy-box (immovable), the cart (pushed along x only)
    and the edge-box near the border.
*/

:- prolog_load_context(directory, Dir),
   directory_file_path(Dir, '../prolog_rules/ontoplan.pl', Rules),
   consult(Rules),
   directory_file_path(Dir, 'query_lang.pl', Lang),
   use_module(Lang),
   directory_file_path(Dir, '../prolog_rules/fixtures/classes.owl', Fixture),
   asserta(fixture_file(Fixture)).

:- use_module(library(semweb/rdf_db)).

load_fixture :-
    fixture_file(File),
    read_file_to_string(File, Text, []),
    scene_kb:load_scene(lang_fixture, Text).

unload_fixture :-
    scene_kb:unload_scene(lang_fixture).

%  The fixture's individual of Name, and the names of individuals.
individual(Name, IRI) :-
    atom_concat('http://www.ontoplan.org/scenes/classes.owl#', Name, IRI).

names(IRIs, Names) :-
    maplist([I, N]>>individual(N, I), IRIs, Unsorted),
    sort(Unsorted, Names).

initial(State) :-
    initial_state(lang_fixture, State).

:- begin_tests(query_lang, [setup(load_fixture), cleanup(unload_fixture)]).

test(instance_of_a_stated_class_and_every_class_above_it, [nondet]) :-
    findall(B, instance_of(B, op:'FixedBody'), Fixed), names(Fixed, [wall]),
    findall(B, instance_of(B, op:'RigidBody'), Rigid),
    names(Rigid, [cart, 'edge-box', 'free-box', 'heavy-box', wall, 'wall-box']),
    findall(B, instance_of(B, dul:'PhysicalObject'), Physical),
    names(Physical, [cart, 'edge-box', 'free-box', 'heavy-box', robot, wall, 'wall-box']),
    individual(robot, Robot),
    instance_of(Robot, soma:'ArtificialAgent'),
    \+ instance_of(Robot, op:'RigidBody').

test(an_unbound_class_is_a_stated_one, [true(Classes == [op:'MovableBody'])]) :-
    individual('free-box', Box),
    findall(P:L, ( instance_of(Box, C), rdf_global_id(P:L, C) ), Found),
    msort(Found, Classes).

test(each_answer_once) :-
    individual(wall, Wall),
    findall(x, instance_of(Wall, dul:'Entity'), [x]),
    initial(S0),
    individual('free-box', Box),
    findall(x, instance_of(Box, op:'MovableBody') during S0, [x]).

test(inferred_classes_need_a_state) :-
    \+ instance_of(_, op:'FreelyMovableBody'),
    \+ instance_of(_, op:'ConstraintOrientedMovableBody').

test(inferred_classes_in_the_initial_state, [nondet]) :-
    initial(S0),
    findall(B, instance_of(B, op:'FreelyMovableBody') during S0, Free),
    names(Free, ['free-box']),
    findall(B, instance_of(B, op:'ConstraintOrientedMovableBody') during S0, Constrained),
    names(Constrained, [cart, 'edge-box', 'wall-box']),
    % a FreelyMovableBody is an instance of MovableBody and of everything above
    individual('free-box', Box),
    instance_of(Box, op:'FreelyMovableBody') during S0,
    ( instance_of(Box, C), C == 'http://www.ontoplan.org/ontology/ontoplan.owl#FreelyMovableBody' ) during S0.

test(inferred_classes_follow_the_state, [nondet]) :-
    % pushed off the wall, the wall-box is free; the cart, pushed beside the free box, takes
    % its +x mRegion away
    After = state(robot(2.9, 2.0, 0.0), [pose('wall-box', 3.0, 2.0, 0.0), pose(cart, 5.2, 2.3, 0.0)]),
    findall(B, instance_of(B, op:'FreelyMovableBody') during After, Free),
    names(Free, ['wall-box']),
    individual('free-box', Box),
    instance_of(Box, op:'ConstraintOrientedMovableBody') during After.

test(the_state_holds_within_during_only) :-
    initial(S0),
    findall(B, ( ( instance_of(B, op:'FreelyMovableBody') during S0 ),
                 \+ instance_of(B, op:'FreelyMovableBody') ), [_]),
    \+ instance_of(_, op:'FreelyMovableBody').

test(a_state_of_another_shape_is_a_domain_error,
     [error(domain_error(_, state(robot(0, 0), [])))]) :-
    instance_of(_, _) during state(robot(0, 0), []).

test(a_state_not_given_is_an_instantiation_error, [error(instantiation_error)]) :-
    instance_of(_, _) during _.

test(sub_properties_answer_for_a_property) :-
    findall(O, triple(_, dul:isSettingFor, O), Set),
    names(Set, Names),
    Names == [cart, 'edge-box', 'free-box', 'heavy-box', p1, p2, robot, wall, 'wall-box', workspace],
    \+ triple(_, op:hasBody, op:'AxisX').

test(subclass_of_and_its_transitive_closure, [nondet]) :-
    findall(C, subclass_of(op:'FreelyMovableBody', C), [Direct]),
    rdf_equal(Direct, op:'MovableBody'),
    findall(C, triple(op:'FreelyMovableBody', transitive(rdfs:subClassOf), C), Up),
    rdf_global_id(dul:'Entity', Entity),
    memberchk(Entity, Up),
    \+ ( member(C, Up), rdf_equal(C, op:'FreelyMovableBody') ),
    subclass_of(op:'FreelyMovableBody', dul:'PhysicalObject').

test(subproperty_of, [nondet]) :-
    subproperty_of(op:hasBody, dul:associatedWith),
    subproperty_of(op:mass, dul:hasDataValue),
    \+ subproperty_of(op:mass, dul:hasRegionDataValue).

test(values_as_prolog_values) :-
    individual('heavy-box', Heavy),
    holds(Heavy, op:mass, M), M =:= 10.0,
    holds(Heavy, op:mass, 10),
    findall(B, holds(B, op:mass, >(5)), [Heavy]),
    findall(B-V, holds(B, op:mass, >=(1.0) -> V), Pairs), length(Pairs, 6),
    findall(B, holds(B, op:mass, in([10, 20])), [Heavy]),
    findall(B, holds(B, op:mass, nin([1.0])), [Heavy]),
    triple(S, op:sceneName, classes), individual(scene, S),
    triple(S, op:sceneName, "classes"),
    triple(S, op:sceneName, N), N == classes.

test(values_of_another_shape_are_a_domain_error, [error(domain_error(_, f(x)))]) :-
    holds(_, op:mass, f(x)).

test(unknown_prefixes_are_named, [error(existence_error(rdf_prefix, nope))]) :-
    Class = nope:'Thing',   % a variable: rdf_meta would expand the name when this is compiled
    instance_of(_, Class).

test(properties_bound_to_their_super_properties_with_include_parents) :-
    individual(cart, Cart),
    findall(P, triple(Cart, include_parents(P), op:'AxisX'), Ps),
    rdf_global_id(op:allowsPushAxis, Allows), rdf_global_id(dul:hasRegion, HasRegion),
    rdf_global_id(dul:associatedWith, Associated),
    msort(Ps, Sorted), msort([Allows, HasRegion, Associated], Sorted),
    individual('heavy-box', Heavy),
    findall(P, triple(Heavy, include_parents(P), 10), Of),
    rdf_global_id(op:mass, Mass), rdf_global_id(dul:hasDataValue, DataValue),
    msort(Of, OfSorted), msort([Mass, DataValue], OfSorted).

test(a_pair_linked_by_two_sub_properties_answers_once,
     [setup(( individual(scene, Scene), individual(wall, Wall),
              rdf_assert(Scene, op:hasRobot, Wall, lang_twice) )),
      cleanup(rdf_unload_graph(lang_twice))]) :-
    individual(scene, Scene), individual(wall, Wall),
    findall(x, triple(Scene, dul:isSettingFor, Wall), [x]),
    findall(P, triple(Scene, include_parents(P), Wall), Ps),
    length(Ps, 4),                           % hasBody, hasRobot, isSettingFor, associatedWith
    sort(Ps, Set), length(Set, 4).

test(transitive_and_reflexive_properties, [nondet]) :-
    individual(scene, Scene), individual(cart, Cart),
    triple(Scene, transitive(dul:associatedWith), Cart),
    \+ triple(Cart, transitive(dul:associatedWith), Cart),
    triple(Cart, reflexive(dul:associatedWith), Cart).

test(is_a_by_the_kind_of_resource, [nondet]) :-
    is_a(op:'PlusX', op:'PushDirection'),
    is_a(op:'PlusX', dul:'Region'),
    is_a(op:'FixedBody', dul:'PhysicalObject'),
    is_a(op:hasBody, dul:isSettingFor),
    individual(wall, Wall),
    is_a(Wall, dul:'PhysicalObject'),
    \+ is_a(Wall, dul:'Abstract').

test(is_a_needs_its_resource, [error(instantiation_error)]) :-
    is_a(_, op:'RigidBody').

test(rdf_meta_expansion_by_declaration) :-
    rdf_meta_expanded(rdf_db, rdf(S, rdf:type, op:'FixedBody'), rdf(S, Type, Fixed)),
    rdf_equal(Type, rdf:type), rdf_equal(Fixed, op:'FixedBody'),
    rdf_meta_expanded(query_lang, triple(S, transitive(rdfs:subClassOf), <(op:x)),
                      triple(S, transitive(Sub), <(X))),
    rdf_equal(Sub, rdfs:subClassOf), rdf_equal(X, op:x),
    rdf_meta_expanded(rdf_db, rdf(S, nope:p, O), rdf(S, nope:p, O)),
    rdf_meta_expanded(inference, kappa(S, op:x, K), kappa(S, op:x, K)).

:- end_tests(query_lang).
