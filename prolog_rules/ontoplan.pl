/** <module> ontoplan rule base: loads every module of the project's reasoning.

Loaded once per process by kb.engine.get_engine().
*/
