/*  plunit suite of api/query.pl:  swipl -g "run_tests, halt" api/query.plt

    Loads the rule base and, as the fixture ontology, the rule base's tiny `classes` scene.
*/

:- use_module(library(http/json)).

:- prolog_load_context(directory, Dir),
   directory_file_path(Dir, '../prolog_rules/ontoplan.pl', Rules),
   consult(Rules),
   directory_file_path(Dir, 'query.pl', Query),
   use_module(Query),
   directory_file_path(Dir, '../prolog_rules/fixtures/classes.owl', Fixture),
   asserta(fixture_file(Fixture)).

load_fixture :-
    fixture_file(File),
    read_file_to_string(File, Text, []),
    scene_kb:load_scene(q_fixture, Text).

unload_fixture :-
    scene_kb:unload_scene(q_fixture).

parsed(Json, Term, Options) :-
    atom_string(Atom, Json),
    atom_json_term(Atom, Term, Options).

answers(Goal, Limit, Json, More) :-
    run_query(Goal, [], Limit, 2.0, answers(Json, More)).

% `X0 = a, X1 = f(X0, X0), ..., XN = f(XN-1, XN-1)`: a term of 2^N nodes sharing its subterms.
shared_goal(N, Goal) :-
    numlist(1, N, Is),
    foldl(shared_goal_, Is, "X0 = a", Goal).

shared_goal_(I, G0, G) :-
    I0 is I - 1,
    format(string(G), "~s, X~d = f(X~d, X~d)", [G0, I, I0, I0]).

:- begin_tests(api_query, [setup(load_fixture), cleanup(unload_fixture)]).

test(offered_predicate_answers, [nondet]) :-
    run_query("body(Scene, B, fixed)", ['Scene'-q_fixture], 10, 2.0, answers(Json, false)),
    sub_string(Json, _, _, _, "\"B\":\"wall\"").

test(answers_too_long_to_write_are_too_large_in_bounded_time) :-
    shared_goal(40, Goal),
    get_time(T0),
    run_query(Goal, [], 1, 2.0, too_large(_)),
    run_query("X is 2**100000000", [], 1, 2.0, too_large(_)),
    get_time(T1),
    T1 - T0 < 4.0,
    shared_goal(3, Small),
    run_query(Small, [], 1, 2.0, answers(_, false)).

test(huge_integers_are_measured_not_written) :-
    X is 2**100000000,
    \+ api_query:json_size_within([json(['X'=X])], 1000000, _),
    api_query:json_size_within([json(['X'=12345])], 1000000, Left),
    Left >= 1000000 - 20.

test(limit_reports_more) :-
    answers("between(1, 5, X)", 2, Json, More),
    More == true,
    parsed(Json, [json(['X'=1]), json(['X'=2])], []).

test(findall_template_stays_unqualified) :-
    answers("findall(body(S, B, movable), body(S, B, movable), L), L = [T|_]", 1, Json, false),
    parsed(Json, [json(Pairs)], []),
    memberchk('T'=Template, Pairs),
    sub_atom(Template, 0, _, _, 'body(').

test(side_effects_refused, [forall(member(G-C, ["shell(ls)"-"shell/1",
                                                 "open(f, write, S)"-"open/3",
                                                 "assert(x)"-"assert/1",
                                                 "asserta(x)"-"asserta/1",
                                                 "nb_setval(k, 1)"-"nb_setval/2",
                                                 "tcp_connect(localhost:80, S, [])"-"tcp_connect/3",
                                                 "scene_kb:load_scene(x, \"\")"-"scene_kb:load_scene(x,\"\")"]))]) :-
    run_query(G, [], 1, 1.0, refused(Culprit, _)),
    normalize_space(string(C1), C),
    normalize_space(string(Culprit1), Culprit),
    split_string(C1, " ", "", Parts), atomic_list_concat(Parts, '', A1),
    split_string(Culprit1, " ", "", Parts2), atomic_list_concat(Parts2, '', A2),
    A1 == A2.

test(variable_goal_refused_by_name) :-
    run_query("member(G, [true]), call(G)", [], 1, 1.0, refused("G", _)).

test(time_limit) :-
    run_query("between(1, inf, X), X < 0", [], 1, 0.2, time_limit).

test(syntax_error_position) :-
    run_query("member(X, [a", [], 1, 1.0, syntax_error(_, Position)),
    integer(Position).

test(errors_are_reported) :-
    run_query("atom_length(X, Y)", [], 1, 1.0, failed(Message)),
    sub_string(Message, _, _, _, "instantiated").

test(prefixed_names_expanded_in_every_argument) :-
    run_query("rdf(S, rdf:type, op:'FixedBody')", [], 10, 2.0, answers(Json, false)),
    parsed(Json, [json(['S'=Wall])], []),
    sub_atom(Wall, _, _, 0, '#wall'),
    run_query("rdf_has(S, rdf:type, op:'FixedBody'), rdf_reachable(op:'FixedBody', rdfs:subClassOf, dul:'PhysicalObject')",
              [], 10, 2.0, answers(Has, false)),
    parsed(Has, [json(['S'=Wall])], []),
    run_query("rdf(S, op:mass, literal(type(xsd:double, '10.0')))", [], 10, 2.0, answers(Typed, false)),
    parsed(Typed, [json(['S'=Heavy])], []),
    sub_atom(Heavy, _, _, 0, '#heavy-box').

test(knowrob_terms_are_offered, [forall(member(G-N, [
        "instance_of(B, dul:'PhysicalObject')"-7,
        "triple(S, dul:isSettingFor, B)"-10,
        "holds(B, op:mass, >(5.0) -> M)"-1,
        "subclass_of(C, op:'MovableBody')"-2,
        "subproperty_of(op:hasBody, P)"-1,
        "is_a(op:'PlusX', dul:'Region')"-1,
        "initial_state(Scene, S0), instance_of(B, op:'FreelyMovableBody') during S0"-1,
        "rdf_global_id(P:L, 'http://www.ontoplan.org/ontology/ontoplan.owl#Robot')"-1]))]) :-
    run_query(G, ['Scene'-q_fixture], 100, 2.0, answers(Json, false)),
    parsed(Json, Answers, []),
    length(Answers, N).

test(knowrob_terms_listed) :-
    forall(member(Name/Arity, [triple/3, holds/3, instance_of/2, subclass_of/2, subproperty_of/2,
                               is_a/2, during/2, rdf_global_id/2]),
           offered_predicate(Name, Arity, _)).

test(during_checks_its_statement, [forall(member(G-C, [
        "shell(ls) during state(robot(0, 0, 0), [])"-"shell/1",
        "(instance_of(B, C), assert(x)) during state(robot(0, 0, 0), [])"-"assert/1",
        "member(G, [shell(ls)]), (call(G) during state(robot(0, 0, 0), []))"-"G",
        "instance_of(B, C) during S, call(S)"-"S"]))]) :-
    run_query(G, [], 1, 1.0, refused(Culprit, _)),
    atom_string(C, Culprit).

test(the_sandbox_checks_what_during_calls, [error(permission_error(call, sandboxed, _), _)]) :-
    api_query:sandbox_checked(query_lang:during(shell(ls), state(robot(0, 0, 0), []))).

test(knowrob_writes_refused, [forall(member(G-C, ["tell(f)"-"tell/1",
                                                   "rdf_assert(a, b, c)"-"rdf_assert/3",
                                                   "kb_project(instance_of(a, b))"-"kb_project/1"]))]) :-
    run_query(G, [], 1, 1.0, refused(Culprit, _)),
    atom_string(C, Culprit).

test(non_ascii_answers_are_escaped, [nondet]) :-
    answers("atom_codes(A, [233, 128512])", 1, Json, false),
    \+ ( string_code(_, Json, C), C > 127 ),
    sub_string(Json, _, _, _, "\\u00e9\\ud83d\\ude00").

test(long_lists_are_arrays, [nondet]) :-      % they were cut to a text of 64 items
    answers("numlist(1, 10000, L)", 1, Json, false),
    parsed(Json, [json(['L'=L])], []),
    numlist(1, 10000, L).

test(lists_nested_too_deep_are_refused) :-
    numlist(1, 40, Levels),
    foldl([_, In, Out]>>format(string(Out), "[~s]", [In]), Levels, "a", Nested),
    format(string(Goal), "L = ~s", [Nested]),
    run_query(Goal, [], 1, 2.0, too_deep(32)).

test(texts_beyond_the_limit_are_refused_before_they_are_made,
     [forall(member(Goal, ["S0 = \"ab\", string_concat(S0, S0, S1), string_concat(S1, S1, S2), atom_string(A, S2), atom_length(A, L), L > 7, atom_concat(A, A, A3), atom_concat(A3, A3, A4), atom_concat(A4, A4, A5), atom_concat(A5, A5, A6), atom_concat(A6, A6, A7), atom_concat(A7, A7, A8), atom_concat(A8, A8, A9), atom_concat(A9, A9, A10), atom_concat(A10, A10, A11), atom_concat(A11, A11, A12), atom_concat(A12, A12, A13), atom_concat(A13, A13, A14), atom_concat(A14, A14, A15), atom_concat(A15, A15, A16), atom_concat(A16, A16, A17), atom_concat(A17, A17, A18), atom_concat(A18, A18, A19), atom_concat(A19, A19, A20)",
                           "X is 2**100000000, atom_length(X, _)",
                           "numlist(1, 300000, L), atomic_list_concat(L, ',', _)"]))]) :-
    run_query(Goal, [], 1, 5.0, resource_limit(text_length, 1000000)).

test(atoms_made_are_counted) :-
    run_query("findall(0'a, between(1, 900000, _), Cs), atom_codes(A, Cs), sub_atom(A, _, 450000, _, _), fail",
              [], 1, 10.0, resource_limit(atom_text, 4000000)),
    nb_setval(api_query_made, made(249999, 0)),
    api_query:text_bounded(api_query:atom_concat(a, b, _)),
    catch(api_query:text_bounded(api_query:atom_concat(a, c, _)), Limit, true),
    Limit == query_limit(atoms, 250000).

test(running_out_of_stack_is_a_resource_limit_answered_at_once) :-
    get_time(T0),
    run_query("length(L, 100000000)", [], 1, 10.0, resource_limit(stack, 268435456)),
    get_time(T1),
    T1 - T0 < 5.0.

:- end_tests(api_query).
