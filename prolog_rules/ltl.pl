:- module(ltl,
    [ nnf/2,
      cosafe/2,
      simplify/3,
      simplify_proposition/3,
      satisfies/2,
      propositional/1
    ]).
/** <module> LTL formulas: negation normal form, co-safety, the paper's simplification, traces.

Formulas are the terms of the project's AST (ARCHITECTURE.md "LTL formulas"): `prop(P)`, `true`,
`false`, `not(F)`, `and(A,B)`, `or(A,B)`, `implies(A,B)`, `iff(A,B)`, `next(F)`,
`eventually(F)`, `always(F)`, `until(A,B)`, `release(A,B)`. A path is the list of argument
numbers leading from the root to a sub-formula, as `arg/3` counts them.

Supported formulas (the contract, section 2): after negation normal form, a conjunction of a
syntactically co-safe formula (atoms, negated atoms, `and`, `or`, `next`, `eventually`, `until`)
and safety conjuncts `always(G)` with G propositional.

Finite-trace semantics: a trace is a list of letters, each a region name or `''` (in no region),
consecutive repeats collapsed. It satisfies F when the strong finite-trace semantics holds at its
first letter: `next` needs a next letter, `eventually` and `until` must be fulfilled within the
trace, `always` and `release` must hold up to its last letter.
*/

%! nnf(+F, -NNF) is det.
%
% NNF is F in negation normal form: negation only in front of propositions, no `implies` or
% `iff`; constants absorb a negation (`not(true)` is `false`). `next` is self-dual.
nnf(F, NNF) :-
    nnf(F, pos, NNF).

nnf(prop(P), Polarity, NNF) :- !,
    ( Polarity == pos -> NNF = prop(P) ; NNF = not(prop(P)) ).
nnf(true, Polarity, NNF) :- !,
    ( Polarity == pos -> NNF = true ; NNF = false ).
nnf(false, Polarity, NNF) :- !,
    ( Polarity == pos -> NNF = false ; NNF = true ).
nnf(not(F), Polarity, NNF) :- !,
    flip(Polarity, Flipped),
    nnf(F, Flipped, NNF).
nnf(implies(A, B), Polarity, NNF) :- !,
    nnf(or(not(A), B), Polarity, NNF).
nnf(iff(A, B), Polarity, NNF) :- !,
    nnf(or(and(A, B), and(not(A), not(B))), Polarity, NNF).
nnf(F, Polarity, NNF) :-
    F =.. [Op|Args],
    dual(Op, Polarity, NNFOp), !,
    nnf_args(Args, Polarity, NNFArgs),
    NNF =.. [NNFOp|NNFArgs].

nnf_args([], _, []).
nnf_args([A|As], Polarity, [N|Ns]) :-
    nnf(A, Polarity, N),
    nnf_args(As, Polarity, Ns).

flip(pos, neg).
flip(neg, pos).

%! dual(?Op, ?Polarity, ?NNFOp) is nondet.
%
% The operator that Op becomes in negation normal form under Polarity (`not` pushed inside).
dual(and,        pos, and).
dual(and,        neg, or).
dual(or,         pos, or).
dual(or,         neg, and).
dual(next,       _,   next).
dual(eventually, pos, eventually).
dual(eventually, neg, always).
dual(always,     pos, always).
dual(always,     neg, eventually).
dual(until,      pos, until).
dual(until,      neg, release).
dual(release,    pos, release).
dual(release,    neg, until).

%! propositional(+F) is semidet.
%
% F has no temporal operator.
propositional(prop(_)) :- !.
propositional(F) :-
    atom(F), !.
propositional(F) :-
    F =.. [Op|Args],
    memberchk(Op, [not, and, or, implies, iff]),
    maplist(propositional, Args).

%! cosafe(+F, -Result) is det.
%
% Result is `ok` when F is supported (see the module header), read through its negation normal
% form; F itself need not be in NNF, so that a refusal can point at F's own operators. Otherwise
% Result is `not_cosafe(Op, NNFOp, Path, Why)`: the first offending operator Op of F (at Path),
% the operator NNFOp it is in NNF (`eventually` under a negation is `always`, `until` is
% `release`), and Why: `not_top_level` (an `always` that is not a top-level conjunct),
% `not_propositional` (a top-level `always` over a temporal formula) or `release`.
cosafe(F, Result) :-
    (   top_conjunct(F, pos, [], Conjunct, Polarity, RevPath),
        conjunct_violation(Conjunct, Polarity, RevPath, Result)
    ->  true
    ;   Result = ok
    ).

%! top_conjunct(+F, +Polarity, +RevPath, -Conjunct, -ConjunctPolarity, -ConjunctRevPath) is nondet.
%
% The conjuncts of F's top-level conjunction in NNF, left to right, with reversed paths.
top_conjunct(not(F), Polarity, RevPath, C, CP, CPath) :- !,
    flip(Polarity, Flipped),
    top_conjunct(F, Flipped, [1|RevPath], C, CP, CPath).
top_conjunct(F, Polarity, RevPath, C, CP, CPath) :-
    conjunction_operands(F, Polarity, Operands), !,
    member(I-OperandPolarity, Operands),
    arg(I, F, Operand),
    top_conjunct(Operand, OperandPolarity, [I|RevPath], C, CP, CPath).
top_conjunct(F, Polarity, RevPath, F, Polarity, RevPath).

conjunction_operands(and(_, _), pos, [1-pos, 2-pos]).
conjunction_operands(or(_, _), neg, [1-neg, 2-neg]).
conjunction_operands(implies(_, _), neg, [1-pos, 2-neg]).

conjunct_violation(F, Polarity, RevPath, not_cosafe(Op, always, Path, not_propositional)) :-
    compound(F), F =.. [Op, Operand],
    dual(Op, Polarity, always), !,
    \+ propositional(Operand),
    reverse(RevPath, Path).
conjunct_violation(F, Polarity, RevPath, Violation) :-
    cosafe_violation(F, Polarity, RevPath, Violation).

%! cosafe_violation(+F, +Polarity, +RevPath, -Violation) is semidet.
%
% The first operator of F that is not syntactically co-safe under Polarity.
cosafe_violation(F, _, _, _) :-
    propositional(F), !, fail.
cosafe_violation(F, Polarity, RevPath, not_cosafe(Op, NNFOp, Path, Why)) :-
    F =.. [Op|_],
    dual(Op, Polarity, NNFOp),
    forbidden(NNFOp, Why), !,
    reverse(RevPath, Path).
cosafe_violation(F, Polarity, RevPath, Violation) :-
    F =.. [Op|Args],
    nth1(I, Args, Arg),
    operand_polarity(Op, I, Polarity, ArgPolarity),
    cosafe_violation(Arg, ArgPolarity, [I|RevPath], Violation), !.

forbidden(always, not_top_level).
forbidden(release, release).

%! operand_polarity(+Op, +ArgNumber, +Polarity, -ArgPolarity) is nondet.
operand_polarity(not, 1, P, Q) :- !, flip(P, Q).
operand_polarity(implies, 1, P, Q) :- !, flip(P, Q).
operand_polarity(iff, _, P, Q) :- !, ( Q = P ; flip(P, Q) ).
operand_polarity(_, _, P, P).

%! simplify(+NNF, +Nonvalid:list, -Psi) is det.
%
% The paper's Algorithm 2 (Evaluate, after F has computed the nonvalid propositions): simplify
% NNF for each nonvalid proposition in turn (Algorithm 1); Psi is `null` as soon as one makes the
% formula infeasible. With no nonvalid proposition Psi is NNF unchanged.
simplify(F, [], F) :- !.
simplify(F, [P|Ps], Psi) :-
    simplify_proposition(P, F, F1),
    (   F1 == null
    ->  Psi = null
    ;   simplify(F1, Ps, Psi)
    ).

%! simplify_proposition(+P, +NNF, -Psi) is det.
%
% The paper's Algorithm 1 for every occurrence of the nonvalid proposition P. On a trace that
% avoids P's region, P is false everywhere; so a positive occurrence is `false`, which goes up
% through every enclosing `and`, `next`, `eventually`, `always` and `until` right operand until a
% disjunction absorbs it: the innermost enclosing sub-formula standing as a disjunct is removed.
% Reaching the root, the formula is infeasible: Psi is `null`. The left operand of `until`
% stands in a disjunction, since `A U B` is `B or (A and next(A U B))`: `until(prop(p3),
% prop(p1))` with p3 nonvalid is `prop(p1)`, not null. Beyond the paper, a negated occurrence
% `not(prop(P))` is `true` and is simplified away. Either way, on every trace that avoids the
% nonvalid regions Psi is equivalent to NNF. Sub-formulas without P are kept as they are.
simplify_proposition(P, F, Psi) :-
    without(P, F, G),
    (   G == false, F \== false
    ->  Psi = null
    ;   Psi = G
    ).

without(P, prop(Q), G) :- !,
    ( Q == P -> G = false ; G = prop(Q) ).
without(P, not(prop(Q)), G) :- !,
    ( Q == P -> G = true ; G = not(prop(Q)) ).
without(_, F, F) :-
    atom(F), !.
without(P, F, G) :-
    F =.. [Op|Args],
    maplist(without(P), Args, NewArgs),
    (   NewArgs == Args
    ->  G = F
    ;   G0 =.. [Op|NewArgs],
        absorb(G0, G)
    ).

%! absorb(+F, -G) is det.
%
% G is F with its constant operands absorbed (one level), preserving the finite-trace meaning
% on non-empty traces: `next(true)` stays, because it still needs a next letter.
absorb(and(A, B), G) :- !, absorb_and(A, B, G).
absorb(or(A, B), G) :- !, absorb_or(A, B, G).
absorb(next(false), false) :- !.
absorb(eventually(C), C) :- atom(C), !.
absorb(always(C), C) :- atom(C), !.
absorb(until(_, C), C) :- atom(C), !.
absorb(until(false, B), B) :- !.
absorb(until(true, B), eventually(B)) :- !.
absorb(release(_, C), C) :- atom(C), !.
absorb(release(false, B), always(B)) :- !.
absorb(release(true, B), B) :- !.
absorb(F, F).

absorb_and(false, _, false) :- !.
absorb_and(_, false, false) :- !.
absorb_and(true, B, B) :- !.
absorb_and(A, true, A) :- !.
absorb_and(A, B, and(A, B)).

absorb_or(true, _, true) :- !.
absorb_or(_, true, true) :- !.
absorb_or(false, B, B) :- !.
absorb_or(A, false, A) :- !.
absorb_or(A, B, or(A, B)).

%! satisfies(+Trace:list, +F) is semidet.
%
% Trace (letters: region names, `''` for no region) satisfies F under the finite-trace semantics
% of the module header, after collapsing consecutive repeats. Evaluated directly, by recursion
% over the positions of the trace; the empty trace satisfies nothing.
satisfies(Trace, F) :-
    collapse(Trace, Letters),
    Letters = [_|_],
    nnf(F, NNF),
    holds(NNF, Letters).

collapse([], []).
collapse([L], [L]) :- !.
collapse([L, L|Rest], Letters) :- !,
    collapse([L|Rest], Letters).
collapse([L|Rest], [L|Letters]) :-
    collapse(Rest, Letters).

%! holds(+NNF, +Suffix:list) is semidet.
%
% NNF holds at the first letter of the non-empty Suffix.
holds(true, _).
holds(prop(P), [L|_]) :-
    L == P.
holds(not(prop(P)), [L|_]) :-
    L \== P.
holds(and(A, B), S) :-
    holds(A, S),
    holds(B, S).
holds(or(A, B), S) :-
    ( holds(A, S) -> true ; holds(B, S) ).
holds(next(F), [_|T]) :-
    T = [_|_],
    holds(F, T).
holds(eventually(F), S) :-
    (   holds(F, S)
    ->  true
    ;   S = [_|T], T = [_|_],
        holds(eventually(F), T)
    ).
holds(always(F), S) :-
    holds(F, S),
    ( S = [_] -> true ; S = [_|T], holds(always(F), T) ).
holds(until(A, B), S) :-
    (   holds(B, S)
    ->  true
    ;   holds(A, S),
        S = [_|T], T = [_|_],
        holds(until(A, B), T)
    ).
holds(release(A, B), S) :-
    holds(B, S),
    (   holds(A, S)
    ->  true
    ;   S = [_] -> true
    ;   S = [_|T], holds(release(A, B), T)
    ).
