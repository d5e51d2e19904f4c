from tslp_core.cli import main

main()
