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
so that no goal can write files, run programs, change the database or the network, or keep its
thread's engine (each request thread has its own; they run side by side) for long. What a goal may allocate outside its stacks
is bounded too: the text built-ins run under text_bounded/1, which refuses to make a text longer
than query_text_limit/1 and counts the atoms they make (atoms live outside the stacks, and no
stack limit stops one atom_concat/3 of two atoms of half a gigabyte). Once answered, a query's
atoms and stacks are given back (reclaim/0). Answers are returned as one JSON text.
*/

:- set_prolog_flag(optimise, true).     % arithmetic compiled: text_bounded/1 runs often

:- use_module(library(sandbox)).
:- use_module(library(time)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(aggregate)).
:- use_module(library(solution_sequences)).
:- use_module(library(http/json)).
:- use_module(library(semweb/rdf_db), [rdf/3, rdf_has/3, rdf_reachable/3]).
:- use_module(query_lang, [during/2, rdf_meta_expanded/3]).

:- multifile sandbox:safe_primitive/1, sandbox:safe_meta_predicate/1.
:- meta_predicate text_bounded(0).

%  text_bounded/1 runs a text built-in, which the sandbox checks as such.
sandbox:safe_meta_predicate(api_query:text_bounded/1).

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

%  text_builtin(Name, Arity): the pure built-ins that make atoms or strings from their
%  arguments, or turn numbers into text; a goal runs them under text_bounded/1.
text_builtin(Name, Arity) :-
    memberchk(Name/Arity,
      [ atom_length/2, atom_concat/3, sub_atom/5, atom_string/2, atom_number/2, atom_codes/2,
        atom_chars/2, char_code/2, upcase_atom/2, downcase_atom/2, atomic_list_concat/2,
        atomic_list_concat/3, term_to_atom/2, number_codes/2, string_concat/3, string_length/2,
        sub_string/5, string_chars/2, string_codes/2, string_to_atom/2, split_string/4,
        number_string/2, term_string/2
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
%    - too_deep(Levels): an answer holds lists nested deeper than Levels;
%    - resource_limit(What, Most): it needed more than it may have of What: `stack` (bytes),
%      `text_length` (characters of one text it makes), `atoms` or `atom_text` (atoms made, and
%      their characters, by the text built-ins; query_atom_limit/2);
%    - failed(Message): it raised an error (the message text).
run_query(Text, Presets, Limit, Seconds, Result) :-
    nb_setval(api_query_made, made(0, 0)),
    findall(R, query_result(Text, Presets, Limit, Seconds, R), [Result]),
    reclaim.

%  The result of run_query/5, whose bindings findall/3 then lets go of, so that reclaim/0 finds
%  nothing of the goal left on the stacks.
query_result(Text, Presets, Limit, Seconds, Result) :-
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
checked(Goal, _, Run) :-
    functor(Goal, Name, Arity),
    pure_builtin(Name, Arity),
    !,
    (   text_builtin(Name, Arity)
    ->  Run = text_bounded(Goal)
    ;   Run = Goal
    ).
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
        catch(call_with_time_limit(WriteSeconds, answers_json(Kept, Max, Json)), Why, true),
        (   var(Why)
        ->  Result = answers(Json, More)
        ;   Why = answer_too_deep(Levels)
        ->  Result = too_deep(Levels)
        ;   Result = too_large(Max)
        )
    ;   E == time_limit_exceeded
    ->  Result = time_limit
    ;   resource_limit(E, What, Most)
    ->  Result = resource_limit(What, Most)
    ;   message_text(E, Full),
        split_string(Full, "\n", "", [Message|_]),
        Result = failed(Message)
    ).

%  resource_limit(+Error, -What, -Most): Error says the goal needed more than it may have. A
%  resource error's context holds the goal's frames, whose arguments (a string of a hundred
%  megabytes) took seconds to make a message of: it is not looked at.
resource_limit(error(resource_error(What), _), What, Most) :-
    (   What == stack
    ->  query_stack_limit(Most)
    ;   Most = 0
    ).
resource_limit(query_limit(What, Most), What, Most).

%! reclaim is det.
%
%  Give back what the query just answered made: its atoms, once it made many of them (atom
%  garbage collection walks the whole atom table; atoms only referenced from the query's
%  finished stacks are found unreferenced), and the stacks it grew.
reclaim :-
    nb_getval(api_query_made, made(Atoms, _)),
    (   Atoms >= 10000
    ->  garbage_collect_atoms
    ;   true
    ),
    garbage_collect,
    trim_stacks.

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

%! answers_json(+Answers, +Max, -Json:string) is det.
%
%  The answers as one JSON text of at most about Max characters; throws answer_too_large when it
%  would be longer, answer_too_deep(Levels) when lists nest deeper than query_list_depth/1.
answers_json(Kept, Max, Json) :-
    maplist(answer_json, Kept, Objects),
    (   json_size_within(Objects, Max, _)
    ->  true
    ;   throw(answer_too_large)
    ),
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
%  lists as arrays (whatever their length: the answer's size bounds them), unbound as null,
%  anything else as its quoted text. Lists nested deeper than query_list_depth/1 throw
%  answer_too_deep(Levels): the JSON readers of clients recurse once per level.
value_json(V, _, @(null)) :- var(V), !.
value_json(V, _, Json) :- integer(V), !, integer_json(V, Json).
value_json(V, _, V) :- number(V), V =:= V, abs(V) =\= inf, !.
value_json(V, _, V) :- atom(V), !.
value_json(V, _, V) :- string(V), !.
value_json(V, Depth, Json) :-
    is_list(V),
    !,
    query_list_depth(Levels),
    (   Depth >= Levels
    ->  throw(answer_too_deep(Levels))
    ;   true
    ),
    query_answer_limit(Max),
    length(V, N),
    (   N > Max                 % each item is a character at least
    ->  throw(answer_too_large)
    ;   true
    ),
    Depth1 is Depth + 1,
    maplist(nested_json(Depth1), V, Json).
value_json(V, _, Text) :-
    query_answer_limit(Max),
    \+ \+ written_within(V, Max, answer_too_large),
    term_string(V, Text, [quoted(true)]).

%  Lists of an answer may nest this deep (a JSON document of the contract may nest 32 levels).
query_list_depth(32).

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

%  At least as many as the decimal digits (and sign) of I, found from its bits.
integer_digits(0, 1) :- !.
integer_digits(I, Digits) :-
    Digits is truncate((msb(abs(I)) + 1) * 0.30103) + 2.

%! written_within(+Term, +Max, +Overflow) is det.
%
%  Throws Overflow when the quoted text of Term would have more than about Max characters,
%  before any of it is written: every atomic leaf counted by its length (an integer by its
%  digits, found from its bits: writing 2**10^8 out takes seconds), every compound by its name
%  and punctuation. The walk sees every path of a term whose subterms are shared, as the writer
%  does (X = f(Y, Y), Y = f(Z, Z), ... is written as a tree of 2^depth nodes), and goes down the
%  last argument without recursion (a list is a chain of them); a cyclic term is measured as
%  the @(Skeleton, Bindings) its text is.
written_within(Term, Max, Overflow) :-
    (   acyclic_term(Term)
    ->  Finite = Term
    ;   term_factorized(Term, Skeleton, Bindings),
        Finite = @(Skeleton, Bindings)
    ),
    written(Finite, count(0), Max, Overflow).

written(V, Count, Max, Overflow) :-
    own_length(V, N),
    arg(1, Count, N0),
    N1 is N0 + N,
    (   N1 > Max
    ->  throw(Overflow)
    ;   nb_setarg(1, Count, N1)
    ),
    (   compound(V), compound_name_arity(V, _, Arity), Arity > 0
    ->  Before is Arity - 1,
        forall(between(1, Before, I), ( arg(I, V, A), written(A, Count, Max, Overflow) )),
        arg(Arity, V, Last),
        written(Last, Count, Max, Overflow)
    ;   true
    ).

%  own_length(+Term, -Characters): what Term's own part of its text takes, at least.
own_length(V, N) :- var(V), !, N = 6.
own_length(V, N) :- integer(V), !, integer_digits(V, N).
own_length(V, N) :- float(V), !, N = 24.
own_length(V, N) :- atom(V), !, atom_length(V, L), N is L + 2.
own_length(V, N) :- string(V), !, string_length(V, L), N is L + 2.
own_length(V, N) :- compound(V), !, compound_name_arity(V, Name, Arity), atom_length(Name, L), N is L + 2 + Arity.
own_length(_, 25).

nested_json(Depth, Value, Json) :-
    value_json(Value, Depth, Json).

%! text_bounded(:Goal) is nondet.
%
%  Goal, a text built-in (text_builtin/2), run when no text it can make is longer than
%  query_text_limit/1 characters (told from its arguments before it runs: one atom_concat/3 or
%  atomic_list_concat/2 call cannot be stopped half-way, and an integer of 10^7 digits takes
%  seconds to turn into text); else it throws query_limit(text_length, Max). The atoms each of
%  its solutions binds are counted against query_atom_limit/2 (query_limit(atoms, Max),
%  query_limit(atom_text, Max)): an atom lives outside the stacks, where no stack limit counts it.
text_bounded(Module:Goal) :-
    made_length(Goal, Most),
    query_text_limit(Max),
    (   Most > Max
    ->  throw(query_limit(text_length, Max))
    ;   true
    ),
    term_variables(Goal, Outputs),
    call(Module:Goal),
    count_atoms(Outputs).

%  A text a query's built-ins make has at most this many characters (as an answer has).
query_text_limit(1000000).

%  query_atom_limit(-Atoms, -Characters): the atoms a query's text built-ins may make, and
%  their characters in all.
query_atom_limit(250000, 4000000).

%! made_length(+Goal, -Most) is det.
%
%  At most how many characters a text made by Goal has, from its bound arguments: their texts
%  added up (a code or character list one character per item; the parts of atomic_list_concat/2,3
%  their texts, and a joining separator once per part), a term written by term_to_atom/2 or
%  term_string/2 as written_within/3 measures it. (One clause per arity, its arguments taken
%  by arg/3: it runs before every text built-in a query calls.)
made_length(atomic_list_concat(Parts, Atom), Most) :-
    !,
    list_text_length(Parts, _, Joined),
    text_length(Atom, A),
    Most is max(Joined, A).
made_length(atomic_list_concat(Parts, Separator, Atom), Most) :-
    !,
    list_text_length(Parts, Items, Joined),
    text_length(Separator, S),
    text_length(Atom, A),
    Most is max(Joined + Items * S, A).
made_length(term_to_atom(Term, Text), Most) :-
    !,
    written_length(Term, Text, Most).
made_length(term_string(Term, Text), Most) :-
    !,
    written_length(Term, Text, Most).
made_length(Goal, Most) :-
    functor(Goal, _, Arity),
    arguments_length(Arity, Goal, Most).

arguments_length(2, Goal, Most) :- !,
    arg(1, Goal, A), argument_length(A, LA),
    arg(2, Goal, B), argument_length(B, LB),
    Most is LA + LB.
arguments_length(3, Goal, Most) :- !,
    arg(1, Goal, A), argument_length(A, LA),
    arg(2, Goal, B), argument_length(B, LB),
    arg(3, Goal, C), argument_length(C, LC),
    Most is LA + LB + LC.
arguments_length(Arity, Goal, Most) :-
    numlist(1, Arity, Positions),
    foldl(argument_length_in(Goal), Positions, 0, Most).

argument_length_in(Goal, I, N0, N) :-
    arg(I, Goal, Arg),
    argument_length(Arg, L),
    N is N0 + L.

argument_length(Arg, L) :-
    (   atom(Arg)
    ->  atom_length(Arg, L)
    ;   var(Arg)
    ->  L = 0
    ;   is_list(Arg)            % of codes or characters
    ->  length(Arg, L)
    ;   text_length(Arg, L)
    ).

%  written_length(?Term, ?Text, -Most): term_to_atom/2 and term_string/2 write Term when it is
%  bound (beyond query_text_limit/1 it is not measured further), else read Text.
written_length(Term, Text, Most) :-
    query_text_limit(Max),
    (   nonvar(Term)
    ->  catch(( written_within(Term, Max, too_long), Written = 0 ), too_long, Written is Max + 1)
    ;   Written = 0
    ),
    text_length(Text, T),
    Most is max(Written, T).

%  list_text_length(+List, -Items, -Characters): a list's items, and their texts' characters.
list_text_length(List, Items, Characters) :-
    (   is_list(List)
    ->  foldl(item_length, List, 0-0, Items-Characters)
    ;   Items = 0, Characters = 0
    ).

item_length(Item, I0-C0, I-C) :-
    I is I0 + 1,
    text_length(Item, L),
    C is C0 + max(L, 1).

%  text_length(+Term, -Characters): the characters of an atomic term's text (an integer's
%  counted from its bits); 0 for anything else, which a text built-in refuses by itself.
text_length(T, N) :- atom(T), !, atom_length(T, N).
text_length(T, N) :- string(T), !, string_length(T, N).
text_length(T, N) :- integer(T), !, integer_digits(T, N).
text_length(T, N) :- float(T), !, N = 24.
text_length(_, 0).

%  count_atoms(+Terms): the atoms in Terms (bindings just made by a text built-in) added to the
%  query's count (api_query_made, set by run_query/5); query_limit(atoms | atom_text, Max)
%  once there are more than query_atom_limit/2 allows.
count_atoms([]) :- !.
count_atoms(Terms) :-
    nb_getval(api_query_made, Made),
    query_atom_limit(MaxAtoms, MaxText),
    terms_atoms(Terms, Made, MaxAtoms, MaxText).

terms_atoms([], _, _, _).
terms_atoms([T|Ts], Made, MaxAtoms, MaxText) :-
    (   atom(T)
    ->  atom_made(T, Made, MaxAtoms, MaxText)
    ;   compound(T)
    ->  term_atoms(T, Made, MaxAtoms, MaxText)
    ;   true
    ),
    terms_atoms(Ts, Made, MaxAtoms, MaxText).

atom_made(Atom, Made, MaxAtoms, MaxText) :-
    arg(1, Made, A0), arg(2, Made, C0),
    atom_length(Atom, L),
    A is A0 + 1, C is C0 + L,
    (   A > MaxAtoms -> throw(query_limit(atoms, MaxAtoms))
    ;   C > MaxText -> throw(query_limit(atom_text, MaxText))
    ;   nb_setarg(1, Made, A), nb_setarg(2, Made, C)
    ).

term_atoms(T, Made, MaxAtoms, MaxText) :-
    (   atom(T)
    ->  atom_made(T, Made, MaxAtoms, MaxText)
    ;   compound(T), compound_name_arity(T, _, Arity), Arity > 0
    ->  Before is Arity - 1,           % down the last argument without recursion, as written/4
        forall(between(1, Before, I), ( arg(I, T, Arg), term_atoms(Arg, Made, MaxAtoms, MaxText) )),
        arg(Arity, T, Last),
        term_atoms(Last, Made, MaxAtoms, MaxText)
    ;   true
    ).

%  message_text(+Error, -Text): the message of Error, made from a copy of it whose long texts
%  and deep subterms are cut (an error's context may hold a query's huge terms).
message_text(E, Text) :-
    shown(E, 8, Shown),
    catch(( '$messages':translate_message(Shown, Lines, []),
            with_output_to(string(Raw), print_message_lines(current_output, '', Lines)),
            split_string(Raw, "", " \n", [Text])
          ), _, fail),
    !.
message_text(E, Text) :-
    term_string(E, Text, [quoted(true), max_depth(16)]).

%  shown(+Term, +Depth, -Shown): Term with texts over 200 characters cut to their start, and
%  subterms below Depth (and arguments past the tenth) left out as '...'.
shown(T, _, T) :- var(T), !.
shown(T, _, Shown) :-
    ( atom(T) ; string(T) ),
    !,
    (   sub_atom(T, 0, 200, _, Start)
    ->  atom_concat(Start, '...', Cut),
        ( string(T) -> atom_string(Cut, Shown) ; Shown = Cut )
    ;   Shown = T
    ).
shown(T, Depth, Shown) :-
    compound(T),
    !,
    (   Depth =< 0
    ->  Shown = '...'
    ;   compound_name_arguments(T, Name, Args),
        length(Args, N),
        (   N > 10
        ->  length(Kept, 10), append(Kept, _, Args), append(Kept, ['...'], Args1)
        ;   Args1 = Args
        ),
        Depth1 is Depth - 1,
        maplist(shown_argument(Depth1), Args1, ShownArgs),
        compound_name_arguments(Shown, Name, ShownArgs)
    ).
shown(T, _, T).

shown_argument(Depth, Argument, Shown) :-
    shown(Argument, Depth, Shown).
