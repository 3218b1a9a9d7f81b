/** <module> ontoplan rule base: loads every module of the project's reasoning.

Loaded once per process by kb.engine.get_engine(). One module per concern:
  - scene_kb: access to the semweb store (the only module that reads RDF);
  - rectangles: the planar geometry of bodies and mRegions;
  - classification: fixed, immovable, jammed and movable bodies, their class in a state, and the
    chains of bodies a push carries along;
  - mregions: manipulation regions in a state;
  - push_effects: how far a push along each direction carries a body;
  - contact: where the robot may touch a movable body (VALIDITYCHECKER's contact rule);
  - accessibility: nonvalid propositions, F(K, Pi) -> M_p;
  - ltl: negation normal form, co-safety, simplification (Algorithm 1), trace satisfaction;
  - inference: INFERENCE, the knowledge part of VALIDITYCHECKER, Evaluate (Algorithm 2);
  - answers: those answers as JSON text, the way they cross to Python.
*/

:- use_module(scene_kb).
:- use_module(rectangles).
:- use_module(classification).
:- use_module(mregions).
:- use_module(push_effects).
:- use_module(contact).
:- use_module(accessibility).
:- use_module(ltl).
:- use_module(inference).
:- use_module(answers).
