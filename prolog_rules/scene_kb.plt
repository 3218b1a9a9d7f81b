:- begin_tests(scene_kb).

:- use_module(library(semweb/rdf11)).

test(workspace_and_robot, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    workspace(kb_c, 0.0, 0.0, 6.0, 4.0),
    robot_radius(kb_c, 0.2),
    robot_max_force(kb_c, 10.0),
    robot_start(kb_c, 0.5, 0.5, 0.0).

test(gravity_read, [setup(load_fixture(regions, kb_r)), cleanup(unload_scene(kb_r))]) :-
    gravity(kb_r, 10.0).

%  The rule base has no default of its own: formulation writes every scene's gravity (its
%  default is kb.scene.GRAVITY), so a scene without one is not a formulated scene.
test(gravity_required_named, [cleanup(unload_scene(kb_g))]) :-
    scene_text([ '<op:Scene rdf:about="#scene"><op:hasWorkspace rdf:resource="#workspace"/>',
                 '<op:hasRobot rdf:resource="#robot"/></op:Scene>' ], [], Text),
    catch(load_scene(kb_g, Text), ontoplan(bad_scene(Message)), true),
    Message == "scene has no numeric op:gravity",
    \+ scene_loaded(kb_g, _).

test(bodies_without_list_index_by_name,
     [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c)),
      true(Bodies == [cart-movable, 'edge-box'-movable, 'free-box'-movable, 'heavy-box'-movable,
                      wall-fixed, 'wall-box'-movable])]) :-
    findall(B-K, body(kb_c, B, K), Bodies).

test(body_numbers, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    body_size(kb_c, cart, 0.6, 0.4),
    body_scene_pose(kb_c, cart, 4.5, 0.8, 0.0),
    body_scene_pose(kb_c, 'heavy-box', 1.0, 3.0, 0.0),   % no op:yaw: 0
    body_mass(kb_c, 'heavy-box', 10.0),
    body_friction(kb_c, 'heavy-box', 0.5),
    \+ body_mass(kb_c, wall, _).

%  The facts of a scene asserted from the term graph_facts/2 reads are those its load made, and
%  asserting them leaves no graph: the rules answer the same either way (kb/local.py asserts).
test(asserted_facts_are_the_loaded_ones,
     [setup(load_fixture(classes, kb_c)), cleanup((unload_scene(kb_c), unload_scene(kb_a)))]) :-
    graph_facts(kb_c, Facts),
    assert_scene(kb_a, Facts),
    \+ rdf_graph(kb_a),
    scene_loaded(kb_a, _),
    forall(member(P/N, [workspace/5, robot_radius/2, robot_max_force/2, robot_start/4, gravity/2,
                        body/3, body_size/4, body_scene_pose/5, body_mass/3, body_friction/3,
                        body_push_axis/3, region/2]),
           ( facts_of(kb_c, P, N, Loaded), facts_of(kb_a, P, N, Asserted),
             assertion(Loaded == Asserted) )),
    assertion(classification:body_kind(kb_a, 'heavy-box', immovable)).

test(asserted_facts_of_another_shape_refused, [cleanup(unload_scene(kb_a))]) :-
    catch(assert_scene(kb_a, scene(nothing)), ontoplan(bad_scene(Message)), true),
    sub_string(Message, 0, _, _, "not the facts of a scene"),
    \+ scene_loaded(kb_a, _).

%  A scene's graph added to its asserted facts holds its triples and leaves its facts alone.
test(graph_added_to_asserted_facts, [cleanup(unload_scene(kb_a))]) :-
    rules_directory(Dir),
    format(atom(File), '~w/fixtures/classes.owl', [Dir]),
    read_file_to_string(File, Text, []),
    load_scene(kb_c, Text), graph_facts(kb_c, Facts), unload_scene(kb_c),
    assert_scene(kb_a, Facts),
    scene_loaded(kb_a, Generation),
    load_scene_graph(kb_a, Text, xml),
    rdf_graph(kb_a),
    scene_loaded(kb_a, Generation),
    graph_facts(kb_a, Facts).

%  facts_of(+Scene, +Name, +Arity, -Rows): the facts of Name/Arity for Scene, in order, without
%  the scene argument.
facts_of(Scene, Name, Arity, Rows) :-
    functor(Head, Name, Arity),
    arg(1, Head, Scene),
    findall(Row, ( scene_kb:Head, Head =.. [_, _|Row] ), Rows).

test(push_axes, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    findall(A, body_push_axis(kb_c, cart, A), [x]),
    findall(A, body_push_axis(kb_c, 'free-box', A), [x, y]),     % none asserted: both
    findall(A, body_push_axis(kb_c, 'wall-box', A), [x, y]).

test(regions, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c)),
               true(Regions == [p1, p2])]) :-
    findall(R, region(kb_c, R), Regions).

test(list_index_orders_and_suffix_is_dropped, [cleanup(unload_scene(kb_i)),
                                               true(Bodies == [zeta, alpha])]) :-
    scene_text([ '<op:Scene rdf:about="#scene"><op:hasWorkspace rdf:resource="#workspace"/>',
                 '<op:hasRobot rdf:resource="#robot"/><op:hasBody rdf:resource="#alpha"/>',
                 '<op:hasBody rdf:resource="#zeta.body"/></op:Scene>',
                 '<op:FixedBody rdf:about="#alpha">', numbers([centerX, centerY, sizeX, sizeY]),
                 '<op:listIndex rdf:datatype="http://www.w3.org/2001/XMLSchema#integer">1</op:listIndex></op:FixedBody>',
                 '<op:FixedBody rdf:about="#zeta.body">', numbers([centerX, centerY, sizeX, sizeY]),
                 '<op:listIndex rdf:datatype="http://www.w3.org/2001/XMLSchema#integer">0</op:listIndex></op:FixedBody>'
               ], Text),
    load_scene(kb_i, Text),
    findall(B, body(kb_i, B, _), Bodies).

test(subclass_of_the_ontology_counts, [cleanup(unload_scene(kb_s))]) :-
    % the class hierarchy comes from ontologies/ontoplan.owl, loaded once beside the scenes
    scene_text([ '<op:Scene rdf:about="#scene"><op:hasWorkspace rdf:resource="#workspace"/>',
                 '<op:hasRobot rdf:resource="#robot"/><op:hasBody rdf:resource="#box"/></op:Scene>',
                 '<op:FreelyMovableBody rdf:about="#box">',
                 numbers([centerX, centerY, sizeX, sizeY, mass, frictionCoefficient]),
                 '</op:FreelyMovableBody>' ], Text),
    load_scene(kb_s, Text),
    rdf_graph(ontoplan),
    body(kb_s, box, movable).

test(reload_replaces, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    scene_loaded(kb_c, G0),
    load_fixture(regions, kb_c),
    scene_loaded(kb_c, G1),
    G1 \== G0,
    findall(B, body(kb_c, B, _), [crate]),
    \+ rdf(_, _, 'http://www.ontoplan.org/scenes/classes.owl#wall', kb_c).

test(unload_forgets, [setup(load_fixture(classes, kb_c))]) :-
    unload_scene(kb_c),
    \+ scene_loaded(kb_c, _),
    \+ body(kb_c, _, _),
    \+ rdf_graph(kb_c).

test(derived_once_per_load, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    flag(kb_derivations, _, 0),
    scene_derived(kb_c, counted_bodies, Before),
    scene_derived(kb_c, counted_bodies, Before),
    flag(kb_derivations, 1, 1),                     % the second call kept the first answer
    load_fixture(regions, kb_c),
    scene_derived(kb_c, counted_bodies, After),
    flag(kb_derivations, 2, 2),                     % a new load derives again
    Before == [cart, 'edge-box', 'free-box', 'heavy-box', wall, 'wall-box'],
    After == [crate].

test(derived_forgotten_at_unload, [setup(load_fixture(classes, kb_c))]) :-
    scene_derived(kb_c, counted_bodies, _),
    unload_scene(kb_c),
    \+ scene_derived(kb_c, counted_bodies, _),
    \+ scene_kb:derived_(kb_c, _, _, _).

%  Threads that ask for the ontology while it is being loaded find all of it, not the part of it
%  in the store so far.
test(ontology_whole_for_threads_racing_to_load_it, [cleanup(ensure_ontology)]) :-
    forall(rdf_graph(G), ( memberchk(G, [ontoplan, ontoplan_dul]) -> rdf_unload_graph(G) ; true )),
    findall(Id, ( between(1, 4, _), thread_create(ontology_triples_seen, Id, []) ), Ids),
    maplist(thread_join, Ids, Statuses),
    assertion(maplist(==(true), Statuses)),
    aggregate_all(count, rdf(_, _, _, ontoplan), Whole),
    forall(retract(triples_seen(N)), assertion(N == Whole)).

:- dynamic triples_seen/1.

ontology_triples_seen :-
    ensure_ontology,
    aggregate_all(count, rdf(_, _, _, ontoplan), N),
    assertz(triples_seen(N)).

test(derived_once_for_all_threads, [setup(load_fixture(classes, kb_c)), cleanup(unload_scene(kb_c))]) :-
    flag(kb_derivations, _, 0),
    scene_derived(kb_c, counted_bodies, Here),
    thread_create(scene_derived(kb_c, counted_bodies, There), Id, []),
    thread_join(Id, Status),
    Status == true,
    flag(kb_derivations, 1, 1),                     % the other thread read the shared term
    var(There),                                     % (thread_create copies the goal)
    Here == [cart, 'edge-box', 'free-box', 'heavy-box', wall, 'wall-box'].

test(thread_copy_drops_unloaded_scenes, [setup(load_fixture(classes, kb_c)),
                                         cleanup(unload_scene(kb_d))]) :-
    scene_derived(kb_c, counted_bodies, _),
    unload_scene(kb_c),
    load_fixture(regions, kb_d),
    scene_derived(kb_d, counted_bodies, _),
    nb_getval(ontoplan_derived, Kept),
    \+ memberchk(derived(kb_c, _, _, _), Kept),
    memberchk(derived(kb_d, _, _, [crate]), Kept).

%  counted_bodies(+Scene, -Bodies): the scene's bodies, counting the calls in flag kb_derivations.
counted_bodies(Scene, Bodies) :-
    flag(kb_derivations, N, N + 1),
    findall(B, body(Scene, B, _), Bodies).

test(not_rdf, [throws(ontoplan(bad_scene(_)))]) :-
    load_scene(kb_bad, "this is not RDF/XML").

test(failed_load_leaves_nothing, [setup(load_fixture(classes, kb_bad))]) :-
    catch(load_scene(kb_bad, "<rdf:RDF xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\"/>"),
          ontoplan(bad_scene(Message)), true),
    once(sub_string(Message, _, _, _, "op:Scene")),
    \+ scene_loaded(kb_bad, _),
    \+ body(kb_bad, _, _),
    \+ rdf_graph(kb_bad).

test(missing_number_named, [cleanup(unload_scene(kb_m))]) :-
    scene_text([ '<op:Scene rdf:about="#scene"><op:hasWorkspace rdf:resource="#workspace"/>',
                 '<op:hasRobot rdf:resource="#robot"/><op:hasBody rdf:resource="#box"/></op:Scene>',
                 '<op:MovableBody rdf:about="#box">', numbers([centerX, centerY, sizeX, sizeY, mass]),
                 '</op:MovableBody>' ], Text),
    catch(load_scene(kb_m, Text), ontoplan(bad_scene(Message)), true),
    Message == "box has no numeric op:frictionCoefficient".

%  scene_text(+Parts, -Text): a scene document with a workspace, a robot and the scene's
%  gravity, plus Parts (atoms, or numbers(Properties): each property with the value 1.0).
%  scene_text(+Parts, +SceneNumbers, -Text): the scene's numbers are SceneNumbers instead.
scene_text(Parts, Text) :-
    scene_text(Parts, [gravity], Text).

scene_text(Parts, SceneNumbers, Text) :-
    maplist(part_text, Parts, Texts),
    numbers_text(SceneNumbers, "9.81", S),
    numbers_text([xMin, yMin], "0.0", W0), numbers_text([xMax, yMax], "5.0", W1),
    numbers_text([radius, maxForce, startX, startY], "1.0", R),
    atomic_list_concat(Texts, Body),
    format(string(Text),
           '<rdf:RDF xml:base="http://www.ontoplan.org/scenes/t.owl" xmlns:op="http://www.ontoplan.org/ontology/ontoplan.owl#" xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">~w<rdf:Description rdf:about="#scene">~w</rdf:Description><op:Workspace rdf:about="#workspace">~w~w</op:Workspace><op:SphereRobot rdf:about="#robot">~w</op:SphereRobot></rdf:RDF>',
           [Body, S, W0, W1, R]).

part_text(numbers(Properties), Text) :- !, numbers_text(Properties, "1.0", Text).
part_text(Atom, Atom).

numbers_text(Properties, Value, Text) :-
    maplist([P, T]>>format(atom(T), '<op:~w rdf:datatype="http://www.w3.org/2001/XMLSchema#double">~w</op:~w>', [P, Value, P]),
            Properties, Texts),
    atomic_list_concat(Texts, Text).

:- end_tests(scene_kb).
