const float ANSWER = 42.0;
