/** <module> ontoplan rule base: loads every module of the project's reasoning.

Loaded once per process by kb.engine.get_engine(). One module per concern:
  - scene_kb: access to the semweb store (the only module that reads RDF);
  - classification: fixed, immovable and movable bodies, their class in a state;
  - mregions: manipulation regions in a state;
  - accessibility: nonvalid propositions, F(K, Pi) -> M_p;
  - ltl: negation normal form, co-safety, simplification (Algorithm 1), trace satisfaction;
  - inference: INFERENCE, the knowledge part of VALIDITYCHECKER, Evaluate (Algorithm 2);
  - answers: those answers as JSON text, the way they cross to Python.
*/

:- use_module(scene_kb).
:- use_module(classification).
:- use_module(mregions).
:- use_module(accessibility).
:- use_module(ltl).
:- use_module(inference).
:- use_module(answers).
