scenario: dynamic
