; nothing here yet

