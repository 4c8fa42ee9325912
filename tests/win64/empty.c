/* The synch stand-in has no code of its own: synch.def forwards every export. */
typedef int translation_unit_is_not_empty;
