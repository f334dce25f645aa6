// placeholder until a source exists
