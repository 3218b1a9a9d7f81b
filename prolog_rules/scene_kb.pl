:- module(scene_kb,
    [ load_scene/2,            % +Scene, +RdfXml
      load_scene/3,            % +Scene, +Text, +Format
      assert_scene/2,          % +Scene, +Facts
      load_scene_graph/3,      % +Scene, +Text, +Format
      ensure_ontology/0,
      graph_facts/2,           % +Scene, -Facts
      unload_scene/1,          % +Scene
      scene_loaded/2,          % ?Scene, ?Generation
      scene_derived/3,         % ?Scene, :Derive, -Value
      workspace/5,             % ?Scene, -XMin, -YMin, -XMax, -YMax
      robot_radius/2,          % ?Scene, -Radius
      robot_max_force/2,       % ?Scene, -Newtons
      robot_start/4,           % ?Scene, -X, -Y, -Yaw
      gravity/2,               % ?Scene, -G
      body/3,                  % ?Scene, ?Body, ?Kind
      body_size/4,             % ?Scene, ?Body, -SizeX, -SizeY
      body_scene_pose/5,       % ?Scene, ?Body, -X, -Y, -Yaw
      body_mass/3,             % ?Scene, ?Body, -Mass
      body_friction/3,         % ?Scene, ?Body, -Mu
      body_push_axis/3,        % ?Scene, ?Body, ?Axis
      region/2                 % ?Scene, ?Region
    ]).
/** <module> Scene access: the only module that reads the semweb store

A scene (RDF/XML or N-Triples written by OntologyFormulation) is loaded into its own named
graph, the project ontology (ontologies/ontoplan.owl) once into the graph `ontoplan` and its
alignment with DUL and SOMA (ontologies/ontoplan-dul.owl) into `ontoplan_dul`. On load, the
scene's individuals are read once into facts indexed by the scene's graph name (graph_facts/2),
because the planner asks for the same numbers thousands of times per second and must not pay RDF
lookups for each. What other modules derive from those facts alone (kinds of the bodies, fixed
footprints) they keep with scene_derived/3, computed once per load of the scene.

The Python side, which formulates every scene it loads itself, hands the rules the same facts as
one term instead (assert_scene/2), and the scene's triples only when a query reads the store
(load_scene_graph/3): the triple store's load was most of the time of loading a scene of 10^4
bodies (bench/README.md, large scenes), for facts the rules then read out of it again. That the
two ways give the same facts is tested (scene_kb.plt, tests/test_scene_facts.py).

Bodies, regions and the robot are individuals `<scene-iri>#<name>`; their names are the IRI
fragments. Kinds: `fixed` (op:FixedBody) or `movable` (op:MovableBody).
*/

:- use_module(library(semweb/rdf11)).
:- use_module(library(semweb/rdf_ntriples)).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(pairs)).

:- rdf_register_prefix(op, 'http://www.ontoplan.org/ontology/ontoplan.owl#').

:- rdf_meta
    individual_of(+, r, r),
    listed(+, r, r, -).

:- meta_predicate scene_derived(?, 2, -).

:- dynamic
    workspace/5, robot_radius/2, robot_max_force/2, robot_start/4, gravity/2,
    body/3, body_size/4, body_scene_pose/5, body_mass/3, body_friction/3, body_push_axis/3,
    region/2, scene_loaded/2, derived_/4.

%  ontology_file(Graph, File): the project ontology, and its alignment with DUL and SOMA (whose
%  subclass axioms the rules do not read; /v1/query's terms do).
:- prolog_load_context(directory, Dir),
   forall(member(Graph-Name, [ontoplan-'ontoplan.owl', ontoplan_dul-'ontoplan-dul.owl']),
          ( directory_file_path(Dir, '../ontologies', Folder),
            directory_file_path(Folder, Name, File),
            assertz(ontology_file(Graph, File)) )).

%! load_scene(+Scene:atom, +RdfXml:string) is det.
%
%  Load the RDF/XML text of a formulated scene into graph Scene, replacing what was there, and
%  read its individuals. Throws ontoplan(bad_scene(Message)) when the graph is not a scene of the
%  project's ontology; nothing of an earlier scene of that name survives a failed load.
load_scene(Scene, RdfXml) :-
    load_scene(Scene, RdfXml, xml).

%! load_scene(+Scene:atom, +Text:string, +Format) is det.
%
%  load_scene/2 for Text in Format: `xml` (RDF/XML) or `ntriples` (N-Triples, which
%  SWI-Prolog parses in C: what the Python side sends, kb/formulation.py scene_to_ntriples).
load_scene(Scene, Text, Format) :-
    ensure_ontology,
    unload_scene(Scene),
    load_graph(Scene, Text, Format),
    catch(( graph_facts(Scene, Facts), assert_facts(Scene, Facts) ), Error,
          ( unload_scene(Scene), throw(Error) )),
    new_generation(Scene).

%! assert_scene(+Scene:atom, +Facts) is det.
%
%  Make Facts the facts of scene Scene, replacing what was there (its graph too), without its
%  triples. Facts is what graph_facts/2 reads from a scene's graph:
%  `scene(workspace(XMin, YMin, XMax, YMax), robot(Radius, MaxForce, X, Y, Yaw), Gravity, Bodies,
%  Regions)`, Bodies `body(Name, X, Y, Yaw, SizeX, SizeY, Movable)` in the scene's order with
%  Movable `fixed` or `movable(Mass, Mu, Axes)`, Regions the regions' names in order; numbers are
%  floats. Throws ontoplan(bad_scene(Message)) for a term of another shape.
assert_scene(Scene, Facts) :-
    ensure_ontology,
    unload_scene(Scene),
    catch(assert_facts(Scene, Facts), Error, ( unload_scene(Scene), throw(Error) )),
    new_generation(Scene).

%! load_scene_graph(+Scene:atom, +Text:string, +Format) is det.
%
%  Load the triples of scene Scene, whose facts assert_scene/2 made, into its graph (as
%  load_scene/3 would; nothing when the graph is there): for goals that read the store.
load_scene_graph(Scene, _, _) :-
    rdf_graph(Scene), !.
load_scene_graph(Scene, Text, Format) :-
    load_graph(Scene, Text, Format).

%  load_graph(+Scene, +Text, +Format): Text's triples into the graph Scene; on an error, no
%  graph is left and not_rdf/1 says what it was.
load_graph(Scene, Text, Format) :-
    scene_base(Scene, Base),
    setup_call_cleanup(
        open_string(Text, In),
        catch(rdf_load(In, [graph(Scene), format(Format), base_uri(Base), silent(true)]),
              E, (unload_graph(Scene), not_rdf(E))),
        close(In)).

scene_base(Scene, Base) :-
    atomic_list_concat(['http://www.ontoplan.org/scenes/', Scene, '.owl'], Base).

unload_graph(Scene) :-
    ( rdf_graph(Scene) -> rdf_unload_graph(Scene) ; true ).

new_generation(Scene) :-
    flag(scene_generation, Generation, Generation + 1),
    assertz(scene_loaded(Scene, Generation)).

%  assert_facts(+Scene, +Facts): the facts of assert_scene/2.
assert_facts(G, scene(workspace(X0, Y0, X1, Y1), robot(Radius, MaxForce, X, Y, Yaw), Gravity,
                      Bodies, Regions)) :-
    is_list(Bodies), is_list(Regions), !,
    assertz(workspace(G, X0, Y0, X1, Y1)),
    assertz(robot_radius(G, Radius)),
    assertz(robot_max_force(G, MaxForce)),
    assertz(robot_start(G, X, Y, Yaw)),
    assertz(gravity(G, Gravity)),
    maplist(assert_body(G), Bodies),
    forall(member(R, Regions), assertz(region(G, R))).
assert_facts(_, Facts) :-
    bad_scene("not the facts of a scene: ~q", [Facts]).

assert_body(G, body(Name, X, Y, Yaw, SX, SY, Movable)) :-
    (   Movable == fixed -> Kind = fixed
    ;   Movable = movable(Mass, Mu, Axes), is_list(Axes) -> Kind = movable
    ;   bad_scene("body ~q is neither fixed nor movable(Mass, Mu, Axes): ~q", [Name, Movable])
    ),
    assertz(body(G, Name, Kind)),
    assertz(body_size(G, Name, SX, SY)),
    assertz(body_scene_pose(G, Name, X, Y, Yaw)),
    (   Kind == movable
    ->  assertz(body_mass(G, Name, Mass)),
        assertz(body_friction(G, Name, Mu)),
        forall(member(Axis, Axes), assertz(body_push_axis(G, Name, Axis)))
    ;   true
    ).

%! scene_loaded(?Scene, ?Generation) is nondet.
%
%  Scene is loaded; Generation changes with every load, so that what other modules derive from a
%  scene can be kept until the scene is loaded again.

%! scene_derived(?Scene, :Derive, -Value) is nondet.
%
%  Value is what call(Derive, Scene, Value) finds for loaded Scene, computed on the first call
%  after each load of the scene and kept until the next (one term per Scene and Derive, so that a
%  reader never sees a part of it). Derive must depend on the scene's facts only, not on a state.
%
%  The kept term is shared by all threads as a clause of derived_/4, and each thread also keeps
%  it in its global variable `ontoplan_derived`, which is read without copying: reading the
%  clause builds the term anew on every call, and the layout of scenario A's sixteen bodies took
%  a tenth of an inference to build.
scene_derived(Scene, Derive, Value) :-
    scene_loaded(Scene, Generation),
    (   nb_current(ontoplan_derived, Kept),
        memberchk(derived(Scene, Derive, Generation, Found), Kept)
    ->  Value = Found
    ;   shared_derived(Scene, Generation, Derive, Found)
    ->  keep_in_thread(derived(Scene, Derive, Generation, Found)),
        Value = Found
    ).

shared_derived(Scene, Generation, Derive, Value) :-
    (   derived_(Scene, Generation, Derive, Kept)
    ->  Value = Kept
    ;   call(Derive, Scene, Derived)
    ->  retractall(derived_(Scene, _, Derive, _)),
        assertz(derived_(Scene, Generation, Derive, Derived)),
        Value = Derived
    ).

%  keep_in_thread(+Entry): add Entry to this thread's `ontoplan_derived`, dropping what it
%  replaces and what belongs to scenes no longer loaded in that generation.
keep_in_thread(Entry) :-
    Entry = derived(Scene, Derive, _, _),
    ( nb_current(ontoplan_derived, Kept) -> true ; Kept = [] ),
    exclude(stale_or_replaced(Scene, Derive), Kept, Current),
    nb_setval(ontoplan_derived, [Entry|Current]).

stale_or_replaced(Scene, Derive, derived(S, D, G, _)) :-
    (   S == Scene, D == Derive
    ->  true
    ;   \+ scene_loaded(S, G)
    ).

%! unload_scene(+Scene:atom) is det.
%
%  Remove the scene's graph and everything read from it or derived from it (no-op for an unknown
%  scene).
unload_scene(Scene) :-
    unload_graph(Scene),
    forall(member(P/N, [workspace/5, robot_radius/2, robot_max_force/2, robot_start/4, gravity/2,
                        body/3, body_size/4, body_scene_pose/5, body_mass/3, body_friction/3,
                        body_push_axis/3, region/2, scene_loaded/2, derived_/4]),
           ( functor(Head, P, N), arg(1, Head, Scene), retractall(Head) )).

%  not_rdf(+Error): what stopped rdf_load/2. A time limit (call_with_time_limit/2 of a
%  request) or a lack of memory passes on; any other error means the text is not RDF.
not_rdf(time_limit_exceeded) :- !,
    throw(time_limit_exceeded).
not_rdf(error(resource_error(R), C)) :- !,
    throw(error(resource_error(R), C)).
not_rdf(E) :-
    bad_scene("not RDF/XML: ~p", [E]).

%! ensure_ontology is det.
%
%  The ontologies (ontology_file/2) in their graphs, each loaded once: before the first scene, and
%  for goals that read the store before any scene is loaded. One thread at a time: a graph is
%  there as soon as its load begins, and a second thread that took it for loaded read an ontology
%  half in the store (a service's first scene and its warm-up, racing).
ensure_ontology :-
    with_mutex(ontoplan_ontology,
               forall(ontology_file(Graph, File), ensure_ontology(Graph, File))).

ensure_ontology(Graph, _) :-
    rdf_graph(Graph), !.
ensure_ontology(Graph, File) :-
    exists_file(File), !,
    rdf_load(File, [graph(Graph), silent(true)]).
ensure_ontology(_, _).

bad_scene(Format, Args) :-
    format(string(Message), Format, Args),
    throw(ontoplan(bad_scene(Message))).

%! graph_facts(+Scene:atom, -Facts) is det.
%  The facts (as assert_scene/2 takes them) of the individuals in the graph of Scene, which must
%  hold exactly one op:Scene; throws ontoplan(bad_scene(Message)) naming what is missing.
graph_facts(G, scene(Workspace, Robot, Gravity, Bodies, Regions)) :-
    findall(S, rdf(S, rdf:type, op:'Scene', G), Scenes),
    (   Scenes = [S] -> true
    ;   Scenes = [] -> bad_scene("no individual of op:Scene", [])
    ;   bad_scene("more than one individual of op:Scene", [])
    ),
    read_workspace(G, S, Workspace),
    read_robot(G, S, Robot),
    number_value(G, S, gravity, Gravity),    % formulation writes it: its default is kb.scene.GRAVITY
    listed(G, S, op:hasBody, BodyIndividuals),
    maplist(read_body(G), BodyIndividuals, Bodies),
    listed(G, S, op:hasRegion, RegionIndividuals),
    maplist(fragment, RegionIndividuals, Regions).

%  listed(+Graph, +Scene, +Property, -Individuals): the individuals the scene links by Property,
%  in the order of their op:listIndex (those without one last, by name), as formulation wrote
%  them; answers list bodies and regions in this order.
listed(G, S, P, Individuals) :-
    findall(key(NoIndex, Index, Name)-I,
            ( rdf(S, P, I, G),
              fragment(I, Name),
              (   rdf(I, op:listIndex, Index0^^_, G), integer(Index0)
              ->  NoIndex = 0, Index = Index0
              ;   NoIndex = 1, Index = 0
              ) ),
            Keyed),
    keysort(Keyed, Sorted),
    pairs_values(Sorted, Individuals).

read_workspace(G, S, workspace(X0, Y0, X1, Y1)) :-
    (   rdf(S, op:hasWorkspace, W, G) -> true
    ;   bad_scene("the scene has no op:hasWorkspace", [])
    ),
    maplist(number_value(G, W), [xMin, yMin, xMax, yMax], [X0, Y0, X1, Y1]).

read_robot(G, S, robot(Radius, MaxForce, X, Y, Yaw)) :-
    (   rdf(S, op:hasRobot, R, G) -> true
    ;   bad_scene("the scene has no op:hasRobot", [])
    ),
    maplist(number_value(G, R), [radius, maxForce, startX, startY],
            [Radius, MaxForce, X, Y]),
    optional_number(G, R, startYaw, 0.0, Yaw).

read_body(G, B, body(Name, X, Y, Yaw, SX, SY, Movable)) :-
    fragment(B, Name),
    (   individual_of(G, B, op:'FixedBody') -> Kind = fixed
    ;   individual_of(G, B, op:'MovableBody') -> Kind = movable
    ;   bad_scene("body ~w is neither op:FixedBody nor op:MovableBody", [Name])
    ),
    maplist(number_value(G, B), [centerX, centerY, sizeX, sizeY], [X, Y, SX, SY]),
    optional_number(G, B, yaw, 0.0, Yaw),
    (   Kind == movable
    ->  number_value(G, B, mass, Mass),
        number_value(G, B, frictionCoefficient, Mu),
        read_push_axes(G, B, Axes),
        Movable = movable(Mass, Mu, Axes)
    ;   Movable = fixed
    ).

%  individual_of(+Graph, +I, +Class): I is asserted in Graph to be of Class or of a subclass
%  (the class hierarchy comes from the ontology graph). Only Graph's own type triples count: two
%  versions of one scene share IRIs.
individual_of(G, I, Class) :-
    rdf(I, rdf:type, C, G),
    rdf_reachable(C, rdfs:subClassOf, Class), !.

%  A movable body without op:allowsPushAxis may be pushed along both axes (the contract's default).
read_push_axes(G, B, Axes) :-
    findall(Axis, ( rdf(B, op:allowsPushAxis, A, G), push_axis(A, Axis) ), Found),
    (   Found == [] -> Axes = [x, y] ; sort(Found, Axes) ).

push_axis(A, x) :- rdf_equal(A, op:'AxisX').
push_axis(A, y) :- rdf_equal(A, op:'AxisY').

%  number_value(+Graph, +Subject, +Property, -Value): the number of the op: property (named by
%  its local name) of Subject in Graph. The literal is read as rdf_db stores it and its lexical
%  form parsed here: rdf11's conversions of every object, and expanding op:Local on every
%  call, were most of the time of reading a scene of 10^4 bodies.
number_value(G, S, Local, Value) :-
    op_property(Local, P),
    (   rdf_db:rdf(S, P, Literal, G), literal_number(Literal, V)
    ->  Value = V
    ;   fragment(S, Name),
        bad_scene("~w has no numeric op:~w", [Name, Local])
    ).

optional_number(G, S, Local, Default, Value) :-
    op_property(Local, P),
    (   rdf_db:rdf(S, P, _, G) -> number_value(G, S, Local, Value) ; Value = Default ).

literal_number(literal(type(_, Lexical)), N) :- !, lexical_number(Lexical, N).
literal_number(literal(Lexical), N) :- lexical_number(Lexical, N).

lexical_number(Lexical, N) :-
    atomic(Lexical),
    catch(atom_number(Lexical, N0), _, fail),
    N is float(N0).

%  op_property(+Local, -IRI): the IRI of the op: property Local, expanded once per name.
:- dynamic op_property_/2.
op_property(Local, IRI) :-
    (   op_property_(Local, IRI0)
    ->  IRI = IRI0
    ;   rdf_global_id(op:Local, IRI),
        assertz(op_property_(Local, IRI))
    ).

%  fragment(+IRI, -Name): an individual's name: the part of its IRI after the last '#', without
%  the suffix `.body` or `.region` that formulation adds where names would collide.
fragment(IRI, Name) :-
    atomic_list_concat(Parts, '#', IRI),
    last(Parts, Fragment),
    (   member(Suffix, ['.body', '.region']),
        atom_concat(Name0, Suffix, Fragment)
    ->  Name = Name0
    ;   Name = Fragment
    ).
