# bench programs are added here
