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

test(non_ascii_answers_are_escaped, [nondet]) :-
    answers("atom_codes(A, [233, 128512])", 1, Json, false),
    \+ ( string_code(_, Json, C), C > 127 ),
    sub_string(Json, _, _, _, "\\u00e9\\ud83d\\ude00").

:- end_tests(api_query).
