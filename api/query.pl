:- module(api_query,
    [ run_query/5,            % +GoalText, +Presets, +Limit, +Seconds, -Result
      offered_predicate/3     % ?Name, ?Arity, -Description
    ]).
/** <module> The read-only Prolog query of the knowledge service (POST /v1/query)

A goal arrives as text and is only ever read as data (term_string/3). Before it runs it must pass
two gates:

  1. a whitelist walk: every goal in it, through the control constructs and the few meta
     predicates listed in meta_spec/1, must be a pure built-in (pure_builtin/2) or one of the
     knowledge base's documented read predicates (offered_predicate/3), KnowRob's read terms of
     api/query_lang.pl among them; module-qualified goals and variables as goals are refused.
     Offered predicates are qualified with their module here, and the prefixed names in their
     arguments expanded as their rdf_meta/1 declarations ask (query_lang:rdf_meta_expanded/3);
  2. library(sandbox)'s safe_goal/1 on the qualified goal, with the offered predicates declared
     safe primitives (their bodies are the rule base's, not the caller's), or, those that call a
     goal of the query (during/2), safe meta-predicates whose goal the sandbox checks.

It then runs under call_with_time_limit/2, for at most Limit answers, with a lower stack limit,
so that no goal can write files, run programs, change the database or the network, or keep the
engine (which serializes every request) for long. Answers are returned as one JSON text.
*/

:- use_module(library(sandbox)).
:- use_module(library(time)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(aggregate)).
:- use_module(library(solution_sequences)).
:- use_module(library(http/json)).
:- use_module(library(semweb/rdf_db), [rdf/3, rdf_has/3, rdf_reachable/3]).
:- use_module(query_lang, [during/2, rdf_meta_expanded/3]).

:- multifile sandbox:safe_primitive/1.

%! offered_predicate(?Name, ?Arity, -Description) is nondet.
%
%  The knowledge base's read predicates a query may call, with the module that defines them
%  (offered/4). Only those that are loaded (current_predicate/1) are offered.
offered_predicate(Name, Arity, Description) :-
    offered(Module, Name, Arity, Description),
    current_predicate(Module:Name/Arity).

%  offered(Module, Name, Arity, Description)
offered(scene_kb, scene_loaded, 2, "scene_loaded(?Scene, ?Generation): the scenes loaded, by knowledge-base id").
offered(scene_kb, workspace, 5, "workspace(?Scene, -XMin, -YMin, -XMax, -YMax)").
offered(scene_kb, robot_radius, 2, "robot_radius(?Scene, -Radius)").
offered(scene_kb, robot_max_force, 2, "robot_max_force(?Scene, -Newtons)").
offered(scene_kb, robot_start, 4, "robot_start(?Scene, -X, -Y, -Yaw)").
offered(scene_kb, gravity, 2, "gravity(?Scene, -G)").
offered(scene_kb, body, 3, "body(?Scene, ?Body, ?Kind): Kind fixed or movable, as declared").
offered(scene_kb, body_size, 4, "body_size(?Scene, ?Body, -SizeX, -SizeY)").
offered(scene_kb, body_scene_pose, 5, "body_scene_pose(?Scene, ?Body, -X, -Y, -Yaw)").
offered(scene_kb, body_mass, 3, "body_mass(?Scene, ?Body, -Mass)").
offered(scene_kb, body_friction, 3, "body_friction(?Scene, ?Body, -Mu)").
offered(scene_kb, body_push_axis, 3, "body_push_axis(?Scene, ?Body, ?Axis): x or y").
offered(scene_kb, region, 2, "region(?Scene, ?Region): the propositional regions").
offered(classification, body_kind, 3, "body_kind(?Scene, ?Body, ?Kind): fixed, immovable, jammed or movable for this robot").
offered(classification, travel_obstacles, 2, "travel_obstacles(+Scene, -Footprints): the bodies that stop a push").
offered(push_effects, push_travel, 6, "push_travel(+Footprint, +Direction, +Obstacles, +Workspace, -Travel, -StoppedBy)").
offered(classification, friction_force, 3, "friction_force(+Scene, +Body, -Newtons): mu m g").
offered(accessibility, nonvalid, 4, "nonvalid(+Scene, ?Region, -Reason, -Detail): regions the robot cannot reach").
offered(accessibility, nonvalid_propositions, 2, "nonvalid_propositions(+Scene, -Nonvalid)").
offered(inference, kappa, 3, "kappa(+Scene, +State, -Bodies): instantiated knowledge in a state").
offered(inference, static_kappa, 2, "static_kappa(+Scene, -Bodies): knowledge of the fixed and immovable bodies").
offered(inference, initial_state, 2, "initial_state(+Scene, -State): E_init as a state term").
offered(inference, validity, 4, "validity(+Scene, +State, +Contacts, -Validity)").
offered(inference, evaluate, 3, "evaluate(+Scene, +Formula, -Evaluation): Algorithm 2 on a formula term").
offered(mregions, push_direction, 1, "push_direction(?Direction): '+x', '-x', '+y', '-y'").
offered(mregions, footprints, 3, "footprints(+Scene, +State, -Footprints)").
offered(mregions, body_mregions, 4, "body_mregions(+Scene, +Footprints, +Body, -MRegions)").
offered(ltl, nnf, 2, "nnf(+Formula, -NNF): negation normal form of a formula term").
offered(ltl, cosafe, 2, "cosafe(+Formula, -Result)").
offered(ltl, simplify, 3, "simplify(+NNF, +Nonvalid, -Psi): Algorithm 1").
offered(ltl, satisfies, 2, "satisfies(+Trace, +Formula): finite-trace semantics").
offered(rdf_db, rdf, 3, "rdf(?S, ?P, ?O): a triple of the semweb store (scenes and ontology)").
offered(rdf_db, rdf_has, 3, "rdf_has(?S, ?P, ?O): rdf/3 with sub-properties").
offered(rdf_db, rdf_reachable, 3, "rdf_reachable(?S, +P, ?O): transitive closure of P").
offered(rdf_prefixes, rdf_global_id, 2, "rdf_global_id(?Prefixed, ?IRI): op:'Robot' and its IRI, either way").
%  KnowRob's read terms (api/query_lang.pl).
offered(query_lang, triple, 3, "triple(?S, ?P, ?O): KnowRob's triple/3, with sub-properties, and super-classes of a given class").
offered(query_lang, holds, 3, "holds(?S, ?P, ?O): KnowRob's holds/3, triple/3 here").
offered(query_lang, instance_of, 2, "instance_of(?I, ?Class): rdf:type, a given class matching every class below it").
offered(query_lang, subclass_of, 2, "subclass_of(?Class, ?Super): rdfs:subClassOf, a given super-class matching every class below it").
offered(query_lang, subproperty_of, 2, "subproperty_of(?P, ?Super): rdfs:subPropertyOf, likewise").
offered(query_lang, is_a, 2, "is_a(+Resource, ?Type): instance_of/2, subclass_of/2 or subproperty_of/2, as fits Resource").
offered(query_lang, during, 2, "Statement during State: Statement with the classes the rule base infers in State (op:FreelyMovableBody, op:ConstraintOrientedMovableBody)").

%  The offered predicates (those loaded) are safe primitives for the sandbox, one clause each,
%  except those that call a goal of the query (during/2), which the sandbox checks through their
%  safe_meta/2 declaration.
%  Load this module after the rule base (prolog_rules/ontoplan.pl).
term_expansion(declare_offered_safe, Clauses) :-
    findall(sandbox:safe_primitive(Module:Head),
            ( offered(Module, Name, Arity, _),
              functor(Head, Name, Arity),
              predicate_property(Module:Head, visible),
              \+ sandbox:safe_meta(Module:Head, _)
            ),
            Clauses).
declare_offered_safe.

%  pure_builtin(Name, Arity): side-effect-free built-ins a query may use.
pure_builtin(Name, Arity) :-
    memberchk(Name/Arity,
      [ true/0, fail/0, false/0, !/0, (=)/2, (\=)/2, (==)/2, (\==)/2, (@<)/2, (@>)/2, (@=<)/2,
        (@>=)/2, compare/3, dif/2, (is)/2, (=:=)/2, (=\=)/2, (<)/2, (>)/2, (=<)/2, (>=)/2,
        var/1, nonvar/1, atom/1, number/1, integer/1, float/1, atomic/1, compound/1,
        callable/1, is_list/1, string/1, ground/1, functor/3, arg/3, (=..)/2, copy_term/2,
        member/2, memberchk/2, length/2, nth0/3, nth1/3, last/2, append/3, reverse/2,
        msort/2, sort/2, sort/4, list_to_set/2, sum_list/2, max_list/2, min_list/2,
        numlist/3, between/3, succ/2, plus/3, keysort/2, pairs_keys_values/3,
        atom_length/2, atom_concat/3, sub_atom/5, atom_string/2, atom_number/2,
        atom_codes/2, atom_chars/2, char_code/2, upcase_atom/2, downcase_atom/2,
        atomic_list_concat/2, atomic_list_concat/3, term_to_atom/2, number_codes/2,
        string_concat/3, string_length/2, sub_string/5, string_chars/2, string_codes/2,
        string_to_atom/2, split_string/4, number_string/2, term_string/2
      ]).

%  meta_spec(Spec): the allowed control constructs and meta predicates, `0` marking the
%  arguments that are goals (each checked like a goal of its own), `?` the others.
meta_spec((0, 0)).
meta_spec((0 ; 0)).
meta_spec((0 -> 0)).
meta_spec((0 *-> 0)).
meta_spec(\+ 0).
meta_spec(call(0)).
meta_spec(once(0)).
meta_spec(ignore(0)).
meta_spec(forall(0, 0)).
meta_spec(findall(?, 0, ?)).
meta_spec(findall(?, 0, ?, ?)).
meta_spec(aggregate_all(?, 0, ?)).
meta_spec(aggregate_all(?, ?, 0, ?)).
meta_spec(bagof(?, 0, ?)).
meta_spec(setof(?, 0, ?)).
meta_spec(? ^ 0).
meta_spec(limit(?, 0)).
meta_spec(offset(?, 0)).
meta_spec(distinct(0)).
meta_spec(distinct(?, 0)).
meta_spec(order_by(?, 0)).
meta_spec(during(0, ?)).

%! run_query(+GoalText:string, +Presets:list, +Limit:integer, +Seconds:float, -Result) is det.
%
%  Read, check and run a goal. Presets is a list of Name-Value: the variable of the goal named
%  Name is bound to Value before it runs (e.g. Scene to a knowledge-base scene id). Result is one of
%    - answers(Json, More): Json a JSON text, a list with one object per answer (variable name
%      to value); More is true when Limit cut the answers short;
%    - syntax_error(Message, Position): the text is not a term (Position: 0-based offset);
%    - refused(Culprit, Why): the goal calls something not offered (Culprit its text);
%    - time_limit: it ran longer than Seconds;
%    - too_large(Max): the answers would be more than Max characters of JSON;
%    - failed(Message): it raised an error (the message text).
run_query(Text, Presets, Limit, Seconds, Result) :-
    catch(read_goal(Text, Goal, Bindings), E, true),
    ignore(( var(E), maplist(preset(Bindings), Presets) )),
    (   nonvar(E)
    ->  syntax_result(E, Result)
    ;   catch(checked(Goal, Bindings, Runnable), Refusal, true),
        (   nonvar(Refusal)
        ->  Refusal = refused(Culprit, Why),
            Result = refused(Culprit, Why)
        ;   catch(sandbox_checked(Runnable), SE, true),
            (   nonvar(SE)
            ->  message_text(SE, Why),
                Result = refused(Text, Why)
            ;   solve(Runnable, Bindings, Limit, Seconds, Result)
            )
        )
    ).

preset(Bindings, Name-Value) :-
    ignore(memberchk(Name = Value, Bindings)).

read_goal(Text, Goal, Bindings) :-
    term_string(Goal, Text, [variable_names(Bindings), syntax_errors(error)]).

syntax_result(error(syntax_error(What), Context), syntax_error(Message, Position)) :-
    !,
    format(string(Message), "syntax error: ~w", [What]),
    (   Context = string(_, Position), integer(Position)
    ->  true
    ;   Position = 0
    ).
syntax_result(E, syntax_error(Message, 0)) :-
    message_text(E, Message).

%! checked(+Goal, +Bindings, -Runnable) is det.
%
%  Goal with every offered predicate qualified by its module, the prefixed names in its arguments
%  expanded as its rdf_meta/1 declaration asks; throws refused(Culprit, Why) at the
%  first goal that is neither offered, a pure built-in nor an allowed meta goal (Culprit its text,
%  with the variable names of the query).
refuse(Culprit, Bindings, Why) :-
    term_string(Culprit, Text, [quoted(true), max_depth(16), variable_names(Bindings)]),
    throw(refused(Text, Why)).

checked(Goal, Bindings, _) :-
    var(Goal),
    !,
    refuse(Goal, Bindings, "a variable cannot be called as a goal").
checked(Goal, Bindings, _) :-
    \+ callable(Goal),
    !,
    refuse(Goal, Bindings, "not a goal").
checked(Module:Goal, Bindings, _) :-
    !,
    refuse(Module:Goal, Bindings, "module-qualified goals are not offered; call the offered predicates unqualified").
checked(Goal, Bindings, Runnable) :-
    functor(Goal, Name, Arity),
    functor(Spec, Name, Arity),
    meta_spec(Spec),
    !,
    Goal =.. [Name|Args],
    Spec =.. [Name|Kinds],
    maplist(checked_argument(Bindings), Kinds, Args, RunArgs),
    Runnable =.. [Name|RunArgs].
checked(Goal, _, Module:Expanded) :-
    functor(Goal, Name, Arity),
    offered(Module, Name, Arity, _),
    !,
    rdf_meta_expanded(Module, Goal, Expanded).
checked(Goal, _, Goal) :-
    functor(Goal, Name, Arity),
    pure_builtin(Name, Arity),
    !.
checked(Goal, Bindings, _) :-
    functor(Goal, Name, Arity),
    refuse(Name/Arity, Bindings, "not one of the offered predicates (GET /v1/query/predicates lists them)").

checked_argument(Bindings, 0, Goal, Run) :- !, checked(Goal, Bindings, Run).
checked_argument(_, ?, Arg, Arg).

sandbox_checked(Runnable) :-
    safe_goal(api_query:Runnable).

%! solve(+Goal, +Bindings, +Limit, +Seconds, -Result) is det.
solve(Goal, Bindings, Limit, Seconds, Result) :-
    Probe is Limit + 1,
    catch(call_with_time_limit(Seconds,
                               with_stack_limit(findall(Bindings, limit(Probe, Goal), All))),
          E, true),
    (   var(E)
    ->  length(All, N),
        (   N > Limit
        ->  More = true, length(Kept, Limit), append(Kept, _, All)
        ;   More = false, Kept = All
        ),
        query_answer_limit(Max),
        answer_write_seconds(WriteSeconds),
        (   catch(call_with_time_limit(WriteSeconds, answers_json(Kept, Max, Json)),
                  time_limit_exceeded, fail)
        ->  Result = answers(Json, More)
        ;   Result = too_large(Max)
        )
    ;   E == time_limit_exceeded
    ->  Result = time_limit
    ;   message_text(E, Full),
        split_string(Full, "\n", "", [Message|_]),
        Result = failed(Message)
    ).

%! ascii_json(+Json:string, -Ascii:string) is det.
%
%  JSON text with every non-ASCII character written as a \uXXXX escape (UTF-16 surrogate pairs
%  above U+FFFF), so that it crosses the foreign interface as plain ASCII.
ascii_json(Json, Ascii) :-
    string_codes(Json, Codes),
    foldl(ascii_code, Codes, Escaped, []),
    string_codes(Ascii, Escaped).

ascii_code(C, [C|T], T) :- C < 128, !.
ascii_code(C, Out, T) :-
    C > 0xFFFF,
    !,
    High is 0xD800 + ((C - 0x10000) >> 10),
    Low is 0xDC00 + ((C - 0x10000) /\ 0x3FF),
    ascii_code(High, Out, Mid),
    ascii_code(Low, Mid, T).
ascii_code(C, Out, T) :-
    format(codes(Out, T), "\\u~|~`0t~16r~4+", [C]).

%  A query may use at most this much stack (the engine's default is far larger).
query_stack_limit(268435456).

%  Its answers may be at most this many characters of JSON: 600 answers of an atom of 90 KB
%  made a text the foreign interface could not hand over, and a body no client wants.
query_answer_limit(1000000).

%! answers_json(+Answers, +Max, -Json:string) is semidet.
%
%  The answers as one JSON text of at most about Max characters; fails when it would be longer.
answers_json(Kept, Max, Json) :-
    catch(maplist(answer_json, Kept, Objects), answer_too_large, fail),
    json_size_within(Objects, Max, _),
    with_output_to(string(Json0), json_write(current_output, Objects, [width(0)])),
    ascii_json(Json0, Json).

%  How long writing the answers out may take, in seconds: it is not the goal's work, and answers
%  that take longer are far beyond query_answer_limit/1 (a term whose subterms are shared, like
%  X = f(Y, Y), Y = f(Z, Z), ..., is written as a tree of 2^depth nodes; an integer of 10^7 digits
%  takes seconds to turn into decimals).
answer_write_seconds(1.0).

%! json_size_within(+Json, +Budget, -Left) is semidet.
%
%  About how many characters Json (a json_write/3 term of answer_json/2) takes, within Budget
%  (Left of it remaining): fails as soon as it would take more, without writing anything.
%  Atoms and strings are measured, never copied.
json_size_within(_, Budget, _) :-
    Budget < 0, !, fail.
json_size_within(json(Pairs), Budget, Left) :- !,
    foldl(pair_size, Pairs, Budget, Left).
json_size_within(@(_), Budget, Left) :- !,
    Left is Budget - 5.
json_size_within(List, Budget, Left) :-
    is_list(List), !,
    foldl(json_size_within_, List, Budget, Left).
json_size_within(Text, Budget, Left) :-
    atomic(Text), \+ number(Text), !,
    atom_length(Text, N),
    Left is Budget - N - 3,
    Left >= 0.
json_size_within(Integer, Budget, Left) :-
    integer(Integer), !,   % measured by its bits: writing 2**10^8 out takes seconds
    (   Integer =:= 0
    ->  Digits = 1
    ;   Digits is truncate((msb(abs(Integer)) + 1) * 0.30103) + 2
    ),
    Left is Budget - Digits,
    Left >= 0.
json_size_within(_, Budget, Left) :-
    Left is Budget - 25,
    Left >= 0.

json_size_within_(Json, Budget, Left) :-
    json_size_within(Json, Budget, Left).

pair_size(Name = Value, Budget, Left) :-
    atom_length(Name, N),
    Budget1 is Budget - N - 4,
    json_size_within(Value, Budget1, Left).

with_stack_limit(Goal) :-
    current_prolog_flag(stack_limit, Old),
    query_stack_limit(Limit),
    setup_call_cleanup(set_prolog_flag(stack_limit, Limit),
                       once(Goal),
                       set_prolog_flag(stack_limit, Old)).

answer_json(Bindings, json(Pairs)) :-
    maplist(binding_json, Bindings, Pairs).

binding_json(Name = Value, Name = Json) :-
    value_json(Value, 0, Json).

%! value_json(+Value, +Depth, -Json) is det.
%
%  A Prolog value as a json_write/3 term: atoms and strings as strings, finite numbers, proper
%  lists (short and shallow) as arrays, unbound as null, anything else as its quoted text.
value_json(V, _, @(null)) :- var(V), !.
value_json(V, _, Json) :- integer(V), !, integer_json(V, Json).
value_json(V, _, V) :- number(V), V =:= V, abs(V) =\= inf, !.
value_json(V, _, V) :- atom(V), !.
value_json(V, _, V) :- string(V), !.
value_json(V, Depth, Json) :-
    Depth < 8,
    is_list(V),
    length(V, N), N =< 1000,
    !,
    Depth1 is Depth + 1,
    maplist(nested_json(Depth1), V, Json).
value_json(V, _, Text) :-
    query_answer_limit(Max),
    \+ \+ writable(V, 64, count(0), Max),
    term_string(V, Text, [quoted(true), max_depth(64)]).

%  An integer as a JSON number when a float could hold it (as it always was), else as its
%  decimal text; one with more digits than an answer may have throws answer_too_large before
%  any of it is written (turning 2**10^8 into decimals is one uninterruptible call of seconds).
integer_json(I, I) :-
    ( I =:= 0 ; msb(abs(I)) < 1023 ), !.
integer_json(I, Text) :-
    query_answer_limit(Max),
    integer_digits(I, Digits),
    (   Digits > Max
    ->  throw(answer_too_large)
    ;   number_string(I, Text)
    ).

integer_digits(I, Digits) :-
    Digits is truncate((msb(abs(I)) + 1) * 0.30103) + 2.

%! writable(+Term, +Depth, !Count, +Max) is det.
%
%  Throws answer_too_large when writing Term to max_depth Depth would write an integer of more
%  than Max digits, or visit more than Max subterms (each at least a character of the answer).
%  Count (count(N), updated in place) bounds the walk, which sees every path of a term whose
%  subterms are shared as the writer does.
writable(V, Depth, Count, Max) :-
    arg(1, Count, N0),
    N is N0 + 1,
    (   N > Max
    ->  throw(answer_too_large)
    ;   nb_setarg(1, Count, N)
    ),
    (   integer(V)
    ->  integer_digits(V, Digits),
        (   Digits > Max -> throw(answer_too_large) ; true )
    ;   compound(V), Depth > 0
    ->  Depth1 is Depth - 1,
        forall(arg(_, V, A), writable(A, Depth1, Count, Max))
    ;   true
    ).

nested_json(Depth, Value, Json) :-
    value_json(Value, Depth, Json).

message_text(E, Text) :-
    catch(( '$messages':translate_message(E, Lines, []),
            with_output_to(string(Raw), print_message_lines(current_output, '', Lines)),
            split_string(Raw, "", " \n", [Text])
          ), _, fail),
    !.
message_text(E, Text) :-
    term_string(E, Text, [quoted(true), max_depth(16)]).
