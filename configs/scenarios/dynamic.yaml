# Dynamic (paper Sec. 3.2): a free walk among boxes and tables carrying 35 LEDs (scenes/objects).
scenario: dynamic
scene: {name: objects}
