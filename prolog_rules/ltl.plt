:- begin_tests(ltl).

:- use_module(ltl).

% The contract's paper examples (p3 nonvalid).
paper_seq(eventually(and(prop(p1), eventually(and(prop(p2), eventually(or(prop(p3), prop(p4)))))))).

test(nnf_pushes_negation_through_temporal_operators) :-
    nnf(not(until(prop(a), eventually(prop(b)))), N),
    N == release(not(prop(a)), always(not(prop(b)))).
test(nnf_of_implies_and_iff) :-
    nnf(implies(prop(a), next(prop(b))), N1),
    N1 == or(not(prop(a)), next(prop(b))),
    nnf(not(iff(prop(a), prop(b))), N2),
    N2 == and(or(not(prop(a)), not(prop(b))), or(prop(a), prop(b))).
test(nnf_of_constants_and_double_negation) :-
    nnf(not(not(and(true, not(false)))), N),
    N == and(true, true).

test(cosafe_sequence_with_safety_conjunct) :-
    cosafe(and(eventually(prop(p1)), always(not(prop(p3)))), ok).
test(cosafe_negated_eventually_is_safety) :-
    cosafe(not(eventually(prop(p3))), ok).
test(cosafe_refuses_always_inside_disjunction) :-
    cosafe(or(eventually(prop(a)), always(not(prop(b)))), R),
    R == not_cosafe(always, always, [2], not_top_level).
test(cosafe_refuses_temporal_operand_of_always) :-
    cosafe(always(eventually(prop(a))), R),
    R == not_cosafe(always, always, [], not_propositional).
test(cosafe_refuses_negated_until_as_release) :-
    cosafe(and(prop(a), not(until(prop(a), prop(b)))), R),
    R == not_cosafe(until, release, [2, 1], release).
test(cosafe_refuses_negated_eventually_below_next) :-
    cosafe(next(not(eventually(prop(a)))), R),
    R == not_cosafe(eventually, always, [1, 1], not_top_level).

test(simplify_disjunct_removed) :-
    simplify(or(eventually(prop(p1)), and(eventually(prop(p2)), eventually(prop(p3)))), [p3], Psi),
    Psi == eventually(prop(p1)).
test(simplify_inner_disjunct_removed) :-
    paper_seq(F),
    simplify(F, [p3], Psi),
    Psi == eventually(and(prop(p1), eventually(and(prop(p2), eventually(prop(p4)))))).
test(simplify_conjunction_is_infeasible) :-
    simplify(and(eventually(prop(p3)), eventually(prop(p1))), [p3], Psi),
    Psi == null.
test(simplify_negated_occurrence_is_true) :-
    simplify(and(eventually(prop(p1)), always(not(prop(p3)))), [p3], Psi),
    Psi == eventually(prop(p1)).
test(simplify_until_left_operand_is_a_disjunct) :-
    simplify(until(prop(p3), prop(p1)), [p3], Psi),
    Psi == prop(p1).
test(simplify_next_true_keeps_next) :-
    simplify(next(not(prop(p3))), [p3], Psi),
    Psi == next(true).
test(simplify_no_nonvalid_keeps_formula) :-
    simplify(and(true, eventually(prop(p1))), [], Psi),
    Psi == and(true, eventually(prop(p1))).
test(simplify_several_nonvalid) :-
    paper_seq(F),
    simplify(F, [p3, p4], Psi),
    Psi == null.

test(satisfies_sequence) :-
    satisfies([p1, '', p2], eventually(and(prop(p1), eventually(prop(p2))))).
test(satisfies_sequence_out_of_order, [fail]) :-
    satisfies([p2, '', p1], eventually(and(prop(p1), eventually(prop(p2))))).
test(satisfies_next_is_next_region) :-
    satisfies([p1, p1, p1, p2], and(prop(p1), next(prop(p2)))).
test(satisfies_next_needs_a_letter, [fail]) :-
    satisfies([p1, p1], next(true)).
test(satisfies_always_on_every_letter, [fail]) :-
    satisfies(['', p1, p3, ''], and(eventually(prop(p1)), always(not(prop(p3))))).
test(satisfies_until) :-
    satisfies([a, a, b], until(prop(a), prop(b))).
test(satisfies_until_unfulfilled, [fail]) :-
    satisfies([a, a], until(prop(a), prop(b))).
test(satisfies_negation_constrains_first_letter) :-
    satisfies(['', p3], not(prop(p3))).
test(satisfies_empty_trace, [fail]) :-
    satisfies([], true).

:- end_tests(ltl).
