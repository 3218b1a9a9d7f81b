:- module(query_lang,
    [ triple/3,                % ?Subject, ?Property, ?Value
      holds/3,                 % ?Subject, ?Property, ?Value
      instance_of/2,           % ?Individual, ?Class
      subclass_of/2,           % ?Class, ?SuperClass
      subproperty_of/2,        % ?Property, ?SuperProperty
      is_a/2,                  % +Resource, ?Type
      during/2,                % :Statement, +State
      rdf_meta_expanded/3      % +Module, +Goal, -Expanded
    ]).
/** <module> KnowRob's read terms over the semweb store, for POST /v1/query

The terms of KnowRob 2's query language that read knowledge (its lang/terms and model/RDFS
modules), over the triples of the store: the ontology, its alignment with DUL and SOMA, and the
scenes whose graphs are loaded. They answer as KnowRob's terms do:

  - triple(?S, ?P, ?O) with RDFS entailment as KnowRob has it: for rdf:type, rdfs:subClassOf and
    rdfs:subPropertyOf a given object matches the stated object and everything above it
    (instance_of(B, op:'RigidBody') for a body stated op:FixedBody), an unbound one is the stated
    object; any other property matches itself and its sub-properties (triple(S, dul:isSettingFor,
    B) for a scene's op:hasBody). P may be wrapped in transitive/1 (its closure, or for the three
    above every object up the hierarchy), reflexive/1, include_parents/1 (an unbound P bound to
    each super-property too); O may be a value, or `<(V)`, `>(V)`, `=<(V)`, `>=(V)`, `=(V)`,
    `in(List)`, `nin(List)`, each also as `Op -> Var` to bind the value found. Literals are
    Prolog values: numbers for the numeric XSD types, atoms otherwise.
  - holds/3 is triple/3 (KnowRob's also converts units, which these values do not carry);
    instance_of/2, subclass_of/2 and subproperty_of/2 are triple/3 with rdf:type,
    rdfs:subClassOf and rdfs:subPropertyOf; is_a/2 is the one of them that fits its first
    argument, which must be bound.
  - `Statement during State`: Statement with the classes the rule base infers in State (a state
    term, as kappa/3 takes it) added to the stated ones: op:FreelyMovableBody or
    op:ConstraintOrientedMovableBody for every body this robot can push, in every scene whose
    graph is loaded. Without a state no body is of those classes: they are not facts of a scene.

Prefixed names (`op:'Robot'`) are expanded in every argument, at run time here and, for every
predicate with an rdf_meta declaration, when the goal is checked (rdf_meta_expanded/3).
*/

:- use_module(library(semweb/rdf_db)).
:- use_module(library(apply)).
:- use_module(library(lists)).
:- use_module(library(error)).
:- use_module('../prolog_rules/scene_kb', [scene_loaded/2, ensure_ontology/0]).
:- use_module('../prolog_rules/inference', [kappa/3]).

:- rdf_register_prefix(dul, 'http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#', [keep(true)]).
:- rdf_register_prefix(soma, 'http://www.ease-crc.org/ont/SOMA.owl#', [keep(true)]).

%  As KnowRob declares it, so that `Statement during State` reads as a term anywhere.
:- op(800, yfx, user:during).

:- rdf_meta
    triple(t, t, t),
    holds(t, t, t),
    instance_of(r, r),
    subclass_of(r, r),
    subproperty_of(r, r),
    is_a(r, r),
    stated(r, r, o),
    taxonomical(r, r),
    class_type(r),
    property_type(r),
    numeric_type(r).

:- meta_predicate during(0, +).

:- multifile sandbox:safe_meta/2.

%  during/2 is safe when its statement is: library(sandbox) checks the statement as a goal.
%  rdf_global_id/2, offered beside these terms, calls nothing (its second argument is `:` only
%  to know the module of the prefixes, and library(sandbox) takes no meta-predicate as a safe
%  primitive).
sandbox:safe_meta(query_lang:during(Statement, _), [Statement]).
sandbox:safe_meta(rdf_prefixes:rdf_global_id(_, _), []).

%  A goal that reads the store finds the ontology there before any scene is loaded.
:- ensure_ontology.

%! triple(?Subject, ?Property, ?Value) is nondet.
%
%  A triple of the store (and, within during/2, of the state), with KnowRob's RDFS entailment
%  and value terms (see the module's header). Each answer once.
triple(S0, P0, O0) :-
    rdf_global_term(S0, S),
    rdf_global_term(P0, P1),
    rdf_global_term(O0, O),
    must_be_resource(S),
    property_query(P1, P, Modifiers),
    value_query(O, Value),
    triple_(S, P, Modifiers, Value).

%! holds(?Subject, ?Property, ?Value) is nondet.
holds(S, P, O) :-
    triple(S, P, O).

%! instance_of(?Individual, ?Class) is nondet.
instance_of(I, C) :-
    triple(I, rdf:type, C).

%! subclass_of(?Class, ?SuperClass) is nondet.
subclass_of(C, Super) :-
    triple(C, rdfs:subClassOf, Super).

%! subproperty_of(?Property, ?SuperProperty) is nondet.
subproperty_of(P, Super) :-
    triple(P, rdfs:subPropertyOf, Super).

%! is_a(+Resource, ?Type) is nondet.
%
%  instance_of/2 for an individual (an owl:NamedIndividual), subclass_of/2 for a class,
%  subproperty_of/2 for a property, and instance_of/2 for any other resource (an individual of a
%  file that does not say owl:NamedIndividual).
is_a(R0, Type) :-
    rdf_global_term(R0, R),
    must_be_resource(R),
    (   var(R) -> instantiation_error(R) ; true ),
    (   rdf(R, rdf:type, owl:'NamedIndividual')
    ->  instance_of(R, Type)
    ;   class_type(C), rdf(R, rdf:type, C)
    ->  subclass_of(R, Type)
    ;   property_type(C), rdf(R, rdf:type, C)
    ->  subproperty_of(R, Type)
    ;   instance_of(R, Type)
    ).

class_type(owl:'Class').
class_type(rdfs:'Class').

property_type(rdf:'Property').
property_type(owl:'ObjectProperty').
property_type(owl:'DatatypeProperty').
property_type(owl:'AnnotationProperty').

%! during(:Statement, +State) is nondet.
%
%  Statement, its terms answering with the classes the rule base infers in State too.
%  State is `state(robot(X, Y, Yaw), [pose(Body, X, Y, Yaw), ...])`. The inferred classes are
%  this thread's backtrackable global variable `query_lang_scope` while Statement runs (a list
%  of Individual-Class), and what it was before once Statement has answered.
during(Statement, State) :-
    state_types(State, Types),
    (   nb_current(query_lang_scope, Outer) -> true ; Outer = [] ),
    b_setval(query_lang_scope, Types),
    call(Statement),
    b_setval(query_lang_scope, Outer).

%  state_types(+State, -Types): Individual-Class of every body this robot can push, in every
%  scene whose graph is loaded, in State.
state_types(State, Types) :-
    must_be_state(State),
    findall(I-Class,
            ( scene_loaded(G, _),
              rdf_graph(G),
              scene_individuals(G, Scene, Base),
              kappa(G, State, Bodies),
              member(body(Name, Local, movable, _, _), Bodies),
              body_individual(G, Scene, Base, Name, I),
              rdf_global_id(op:Local, Class) ),
            Types).

must_be_state(State) :-
    (   var(State)
    ->  instantiation_error(State)
    ;   State = state(robot(X, Y, Yaw), Poses),
        maplist(number, [X, Y, Yaw]),
        is_list(Poses),
        forall(member(Pose, Poses),
               ( Pose = pose(Body, BX, BY, BYaw), atom(Body), maplist(number, [BX, BY, BYaw]) ))
    ->  true
    ;   domain_error('state(robot(X, Y, Yaw), [pose(Body, X, Y, Yaw), ...])', State)
    ).

%  scene_individuals(+Graph, -Scene, -Base): the op:Scene individual of Graph, and the IRI its
%  individuals' names follow (ARCHITECTURE.md: `<scene-iri>#<name>`).
scene_individuals(G, Scene, Base) :-
    rdf(Scene, rdf:type, op:'Scene', G),
    sub_atom(Scene, Before, 1, After, '#'),
    sub_atom(Scene, _, After, 0, Fragment),
    \+ sub_atom(Fragment, _, _, _, '#'),
    !,
    Length is Before + 1,
    sub_atom(Scene, 0, Length, _, Base).

%  body_individual(+Graph, +Scene, +Base, +Name, -Individual): the body Name of the scene, whose
%  IRI has the suffix `.body` when its name would clash with another individual's.
body_individual(G, Scene, Base, Name, I) :-
    atom_concat(Base, Name, Plain),
    (   rdf(Scene, op:hasBody, Plain, G)
    ->  I = Plain
    ;   atom_concat(Plain, '.body', Suffixed),
        rdf(Scene, op:hasBody, Suffixed, G),
        I = Suffixed
    ).

%  stated(?S, ?P, ?O): a triple of the store, or the type of a body in the state of during/2.
stated(S, P, O) :-
    rdf(S, P, O).
stated(S, rdf:type, Class) :-
    nb_current(query_lang_scope, Types),
    Types \== [],
    member(S-Class, Types).

%  triple_(?S, ?P, +Modifiers, +Value): triple/3 once its arguments are read. Each answer comes
%  once without a table of those given: where two ways lead to one answer (two stated types
%  below the class asked, two sub-properties linking the same pair) only the first counts, found
%  again by a lookup of the bound subject and object (a table would grow outside the query's
%  stacks, with every triple of the store).
triple_(S, P, Modifiers, Value) :-
    selectchk(reflexive, Modifiers, Others),
    !,
    (   reflexive_value(S, Value)
    ;   Value = value(_, Out),
        triple_(S, P, Others, Value),
        Out \== S
    ).
triple_(S, P, Modifiers, Value) :-
    atom(P),
    taxonomical(P, Hierarchy),
    !,
    taxonomical_triple(S, P, Hierarchy, Modifiers, Value).
triple_(S, P, Modifiers, Value) :-
    atom(P),
    !,
    (   memberchk(transitive, Modifiers)
    ->  transitive_triple(S, P, Value)
    ;   read_value(has, S, P, Value)
    ).
triple_(S, P, Modifiers, Value) :-
    (   memberchk(transitive, Modifiers) -> instantiation_error(P) ; true ),
    (   memberchk(include_parents, Modifiers)
    ->  stated(S, Stated, O),
        rdf_reachable(Stated, rdfs:subPropertyOf, P),
        once(( stated(S, First, O), rdf_reachable(First, rdfs:subPropertyOf, P) )),
        First == Stated,
        value_matches(Value, O)
    ;   read_value(stated, S, P, Value)
    ).

%  taxonomical(?Property, ?Hierarchy): the properties whose objects KnowRob matches with the
%  objects above them in Hierarchy.
taxonomical(rdf:type, rdfs:subClassOf).
taxonomical(rdfs:subClassOf, rdfs:subClassOf).
taxonomical(rdfs:subPropertyOf, rdfs:subPropertyOf).

taxonomical_triple(S, P, Hierarchy, _, value(equal(Object), Object)) :-
    atom(Object),
    !,
    (   var(S)
    ->  rdf_reachable(Below, Hierarchy, Object),
        stated(S, P, Below),
        first_above(S, P, Hierarchy, Object, Below)
    ;   once(( stated(S, P, Stated), rdf_reachable(Stated, Hierarchy, Object) ))
    ).
taxonomical_triple(S, P, Hierarchy, Modifiers, Value) :-
    (   memberchk(transitive, Modifiers)
    ->  stated(S, P, Stated),
        rdf_reachable(Stated, Hierarchy, O),
        first_above(S, P, Hierarchy, O, Stated)
    ;   stated(S, P, O)
    ),
    value_matches(Value, O).

%  first_above(+S, +P, +Hierarchy, +Above, +Stated): Stated is the first object S has by P
%  that is Above or below it.
first_above(S, P, Hierarchy, Above, Stated) :-
    once(( stated(S, P, First), rdf_reachable(First, Hierarchy, Above) )),
    First == Stated.

%  transitive_triple(?S, +P, +Value): O reached from S by one or more P (or sub-properties).
transitive_triple(S, P, value(equal(O), O)) :-
    atom(O),
    !,
    (   nonvar(S)
    ->  once(reaches(S, P, O))
    ;   rdf_reachable(S, P, O),
        ( S \== O -> true ; once(reaches(O, P, O)) )
    ).
transitive_triple(S, P, Value) :-
    (   nonvar(S)
    ->  true
    ;   rdf_has(S, P, X, Real),              % each subject once: at its first triple
        once(rdf_has(S, P, FirstX, FirstReal)),
        FirstX-FirstReal == X-Real
    ),
    rdf_reachable(S, P, O),
    ( O \== S -> true ; once(reaches(S, P, S)) ),
    value_matches(Value, O).

%  reaches(+S, +P, ?O): O one or more P (or sub-properties) away from S.
reaches(S, P, O) :-
    has(S, P, Next),
    \+ Next = literal(_),
    rdf_reachable(Next, P, O).

%  has(?S, +P, ?O): rdf_has/3 (P or a sub-property), each pair once: rdf_has/3 answers once
%  for each sub-property that links them.
has(S, P, O) :-
    rdf_has(S, P, O, Real),
    once(rdf_has(S, P, O, First)),
    First == Real.

reflexive_value(S, value(Test, Out)) :-
    (   nonvar(S)
    ->  value_test(Test, S),
        Out = S
    ;   Test = equal(O), atom(O)
    ->  S = O,
        Out = O
    ).

%  read_value(+Reader, ?S, ?P, +Value): a triple Reader (stated/3, or has/3 with
%  sub-properties) finds whose object matches Value; a resource or literal named by an atom is
%  looked up, not enumerated.
read_value(Reader, S, P, value(equal(X), Out)) :-
    atom(X),
    !,
    (   call(Reader, S, P, X),
        Out = X
    ;   call(Reader, S, P, literal(L)),
        value_matches(value(equal(X), Out), literal(L))
    ).
read_value(Reader, S, P, Value) :-
    call(Reader, S, P, O),
    value_matches(Value, O).

%  property_query(+P, -Property, -Modifiers): P without KnowRob's wrappers, which it names.
property_query(P, P, []) :-
    var(P), !.
property_query(transitive(P0), P, [transitive|Ms]) :- !, property_query(P0, P, Ms).
property_query(reflexive(P0), P, [reflexive|Ms]) :- !, property_query(P0, P, Ms).
property_query(include_parents(P0), P, [include_parents|Ms]) :- !, property_query(P0, P, Ms).
property_query(P, P, []) :-
    must_be_resource(P).

%  value_query(+O, -Value): `value(Test, Out)`, Out the value found (O itself when O is unbound).
value_query(O, value(any, O)) :-
    var(O), !.
value_query((Query -> Out), value(Test, Out)) :-
    nonvar(Query), !,
    value_query(Query, value(Test, _)).
value_query(=(X), Value) :- !,
    (   var(X) -> Value = value(any, X) ; value_query_term(X), Value = value(equal(X), _) ).
value_query(Term, value(compare(Op, X), _)) :-
    compound(Term),
    compound_name_arguments(Term, Op, [X]),
    memberchk(Op, [<, >, =<, >=]),
    !,
    (   var(X) -> instantiation_error(X) ; true ).
value_query(in(List), value(in(List), _)) :- !, must_be(list, List).
value_query(nin(List), value(nin(List), _)) :- !, must_be(list, List).
value_query(X, value(equal(X), _)) :-
    value_query_term(X).

value_query_term(X) :-
    (   atomic(X)
    ->  true
    ;   X = Prefix:_, atom(Prefix)
    ->  existence_error(rdf_prefix, Prefix)
    ;   domain_error('a value, or <(V), >(V), =<(V), >=(V), =(V), in(List), nin(List)', X)
    ).

must_be_resource(R) :-
    (   var(R) -> true
    ;   atom(R) -> true
    ;   R = Prefix:_, atom(Prefix) -> existence_error(rdf_prefix, Prefix)
    ;   type_error(rdf_resource, R)
    ).

%  value_matches(+Value, +Object): the object of a triple passes Value's test; Out is its value.
value_matches(value(Test, Out), Object) :-
    object_value(Object, V),
    value_test(Test, V),
    Out = V.

value_test(any, _).
value_test(equal(X), V) :-
    same_value(V, X).
value_test(compare(Op, X), V) :-
    (   number(V), number(X)
    ->  compare_numbers(Op, V, X)
    ;   atomic(V), atomic(X), \+ number(V), \+ number(X)
    ->  atom_string(V, VS), atom_string(X, XS),
        compare(Order, VS, XS),
        order_satisfies(Op, Order)
    ).
value_test(in(List), V) :-
    once(( member(X, List), same_value(V, X) )).
value_test(nin(List), V) :-
    \+ ( member(X, List), same_value(V, X) ).

compare_numbers(<, V, X) :- V < X.
compare_numbers(>, V, X) :- V > X.
compare_numbers(=<, V, X) :- V =< X.
compare_numbers(>=, V, X) :- V >= X.

order_satisfies(<, <).
order_satisfies(>, >).
order_satisfies(=<, Order) :- Order \== (>).
order_satisfies(>=, Order) :- Order \== (<).

same_value(V, X) :-
    (   number(V), number(X)
    ->  V =:= X
    ;   atomic(V), atomic(X), \+ number(V), \+ number(X)
    ->  atom_string(V, Text), atom_string(X, Text)
    ).

%  object_value(+Object, -Value): a resource as its IRI, a literal as a Prolog value.
object_value(literal(Literal), Value) :- !,
    literal_value(Literal, Value).
object_value(Resource, Resource).

literal_value(type(Type, Lexical), Value) :-
    numeric_type(Type),
    catch(atom_number(Lexical, Number), _, fail),
    !,
    Value = Number.
literal_value(type(_, Lexical), Lexical) :- !.
literal_value(lang(_, Text), Text) :- !.
literal_value(Text, Text).

numeric_type(xsd:double).
numeric_type(xsd:float).
numeric_type(xsd:decimal).
numeric_type(xsd:integer).
numeric_type(xsd:int).
numeric_type(xsd:long).
numeric_type(xsd:short).
numeric_type(xsd:byte).
numeric_type(xsd:nonNegativeInteger).
numeric_type(xsd:positiveInteger).
numeric_type(xsd:nonPositiveInteger).
numeric_type(xsd:negativeInteger).
numeric_type(xsd:unsignedLong).
numeric_type(xsd:unsignedInt).
numeric_type(xsd:unsignedShort).
numeric_type(xsd:unsignedByte).

%! rdf_meta_expanded(+Module, +Goal, -Expanded) is det.
%
%  Goal, a goal of a predicate of Module, with the prefixed names in its arguments expanded as
%  that predicate's rdf_meta/1 declaration asks (`r` resources, `o` objects, `t` anywhere in the
%  term), as rdf_meta expands them in compiled code; a name of an unknown prefix is left for the
%  predicate to report. Goal itself when the predicate has no declaration.
rdf_meta_expanded(Module, Goal, Expanded) :-
    compound(Goal),
    compound_name_arity(Goal, Name, Arity),
    compound_name_arity(General, Name, Arity),
    rdf_prefixes:rdf_meta_specification(General, Module, Spec),
    !,
    Goal =.. [Name|Args],
    Spec =.. [_|Kinds],
    maplist(expanded_argument, Kinds, Args, ExpandedArgs),
    Expanded =.. [Name|ExpandedArgs].
rdf_meta_expanded(_, Goal, Goal).

expanded_argument(r, A, E) :- !,
    catch(rdf_global_id(A, E), error(existence_error(rdf_prefix, _), _), E = A).
expanded_argument(o, A, E) :- !,
    catch(rdf_global_object(A, E), error(existence_error(rdf_prefix, _), _), E = A).
expanded_argument(t, A, E) :- !,
    rdf_global_term(A, E).
expanded_argument(_, A, A).
